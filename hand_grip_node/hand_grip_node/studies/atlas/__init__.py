"""The grip atlas (issue 6): Algorithm 2 solved in advance over a grid of cases.

``spec`` (the cases and their poses; all the node's lookup needs), ``run`` (one case),
``store`` (Parquet rows and provenance), ``sweep`` (every case on Dask, the CLI). Nothing is
imported here, so importing the spec never loads the sweep's Dask.
"""
