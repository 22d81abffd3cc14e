"""What an element does along its axis: the one name the kinematics and the model share."""

import enum


class Motion(enum.Enum):
    """What an element does along its axis."""

    ROTATION = "rotation"
    TRANSLATION = "translation"
