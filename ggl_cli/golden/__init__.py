"""Golden-image testing: the one golden check (``check``), image comparison (``compare``),
golden PNG files (``metadata``), ``ggl test``/``ggl diff`` (``runner``), reports (``report``,
``junit``) and the pytest plugin (``pytest_plugin``)."""
