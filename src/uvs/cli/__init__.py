"""The ``uvs`` command."""
