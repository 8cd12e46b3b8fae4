"""granflow: DEM parameter sweeps of granular flows down rough, vibrated inclines."""

__version__ = "0.1.0"
