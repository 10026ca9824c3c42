"""Reading scene files: YAML with line marks kept, and path resolution against the scene file."""
