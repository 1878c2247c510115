"""The skills: sequences of C++ control phases that do the task from force signals alone.

- :mod:`.mount` — touchdown, drive search with a virtual fence, edge discrimination and the
  three-rotation insertion (paper II).
- :mod:`.drive` — torquing strokes, the ratchet and the run to seat (paper III-B, III-C, IV-A).
"""

from .base import Knowledge, Recorder, SkillAbort
from .drive import DriveOutcome, DriveParams, Driver
from .mount import Mounter, MountOutcome, MountParams

__all__ = ["DriveOutcome", "DriveParams", "Driver", "Knowledge", "Mounter", "MountOutcome", "MountParams", "Recorder", "SkillAbort"]
