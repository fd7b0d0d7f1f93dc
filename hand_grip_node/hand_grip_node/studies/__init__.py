"""Studies built on the search: the grip atlas, its lookup, the Table 2 sampler, the reproduction."""
