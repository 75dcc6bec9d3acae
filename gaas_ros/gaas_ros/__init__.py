"""gaas_ros: hierarchical control under general approximate alternating simulation (gAAS)."""

__version__ = "0.1.0"
