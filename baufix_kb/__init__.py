"""The baufix domain: bolted toy assemblies (plans, mating feature graphs, matching,
AND/OR graphs, grammar learning, vision, and the functions baufix.yaml names)."""
