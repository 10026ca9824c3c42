"""Asset loaders: files on disk -> CPU data (numpy arrays). No GPU objects here."""
