"""Motion libraries: a tree of clips compressed on Dask distributed, recorded in an SQLite catalogue.

See ``docs/library.md``: :mod:`loligo.library.run` (the Dask work), :mod:`loligo.library.catalogue`,
:mod:`loligo.library.tree` (sources, outputs, settings), :mod:`loligo.library.clip_job` (one clip on a worker).
"""
