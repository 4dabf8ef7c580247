"""Import every command module so that each registers itself on ``app``."""

from . import stability_cmd  # noqa: F401
