"""Import every command module so that each registers itself on ``app``."""

from . import simulate_cmd  # noqa: F401
from . import stability_cmd  # noqa: F401
from . import plot_cmd  # noqa: F401
from . import sweep_cmd  # noqa: F401
from . import reproduce_cmd  # noqa: F401
from . import animate_cmd  # noqa: F401
from . import ensemble_cmd  # noqa: F401
from . import explore_cmd  # noqa: F401  (imports Panel only when the command runs)
from . import verify_cmd  # noqa: F401
from . import continue_cmd  # noqa: F401
