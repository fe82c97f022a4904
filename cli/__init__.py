"""The ``ndt-xr`` command line (installed as the package ``ndt_xr_cli``).

A thin typer layer over the public API of :mod:`ndt_xr`: parse, call, format.
Heavy libraries (xarray, dask, astropy, matplotlib) are imported inside command
bodies so ``ndt-xr --help`` starts quickly.
"""
