"""Validation campaigns: many design variants, each checked like ``rotorstab validate``.

``plan`` (TOML plans, variants), ``tasks`` (what runs on a worker, task identity),
``store`` (the SQLite results database), ``runner`` (submit, collect, resume),
``results`` (``results.json``, analysis, the flat rows), ``export`` (CSV / Parquet). The command line lives in
``comparisons.cli``; nothing here prints.
"""
