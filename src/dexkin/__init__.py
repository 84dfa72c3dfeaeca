"""dexkin: kinematics of dextrous manipulation with multifingered hands.

Implements Han & Trinkle, "The Instantaneous Kinematics of Manipulation": contact coordinates on
Gauss-framed surfaces, Montana's contact kinematics, contact models, and (in later stages) the
manipulation kinematics of multifingered hands.  Conventions: docs/conventions.md.
"""

from dexkin import contact, lie, surfaces
from dexkin.exceptions import DexkinError

__version__ = "0.1.0"

__all__ = ["DexkinError", "__version__", "contact", "lie", "surfaces"]
