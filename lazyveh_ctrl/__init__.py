"""lazyveh-ctrl: vehicle lateral dynamics on python-control."""
