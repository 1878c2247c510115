"""The skills: sequences of C++ control phases that do the task from force signals alone.

- :mod:`.mount` — touchdown, drive search with a virtual fence, edge discrimination and the
  three-rotation insertion (paper II).
"""

from .base import Knowledge, Recorder, SkillAbort
from .mount import Mounter, MountOutcome, MountParams

__all__ = ["Knowledge", "Mounter", "MountOutcome", "MountParams", "Recorder", "SkillAbort"]
