"""Bundled knowledge bases (YAML), shipped as package data; `ernest kb list` shows them."""
