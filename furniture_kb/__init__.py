"""The furniture domain: table and room scenes from 3-D object sets."""
