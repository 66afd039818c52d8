"""Importers: articulography recordings (MOCHA-TIMIT EMA, Wisconsin X-ray microbeam, Haskins IEEE
rate-comparison MVIEW .mat) -> fitting corpora."""
