"""Local worker processes that die with their parent, and clear errors when they cannot start.

    guard_main("run_sweep")                  # first thing in a function that spawns workers
    with process_pool(workers) as pool:      # spawn context; workers exit if the parent dies
        try:
            ...
        except BrokenProcessPool as e:
            raise explain_broken_pool(e, "run_sweep") from e

Why each piece:

- A ``ProcessPoolExecutor`` worker waits on a pipe whose write end it holds itself, so after
  ``kill -9`` of the parent it never sees end-of-file and waits forever, orphaned. Each worker
  of :func:`process_pool` asks Linux to SIGKILL it when its parent dies (``PR_SET_PDEATHSIG``)
  and, on every platform, watches its parent from a daemon thread.
- The multiprocessing resource tracker (started by the pool's first lock under ``spawn``)
  exits when the last holder of its pipe closes it: the parent and, since ``spawn`` passes
  the pipe on, every worker. Once the workers die with the parent, so does the tracker.
- Under ``spawn`` each worker imports the main script again (as ``__mp_main__``). A script
  that starts workers from its top level without ``if __name__ == "__main__":`` would start
  them again in every worker; :func:`guard_main` makes that an error that says what to add.
"""

from __future__ import annotations

import ast
import concurrent.futures as cf
import multiprocessing as mp
import os
import signal
import sys
import threading

__all__ = ["explain_broken_pool", "guard_main", "process_pool"]

_PR_SET_PDEATHSIG = 1  # <linux/prctl.h>
_PARENT_POLL_S = 0.5  # how often the watcher thread looks for its parent
_ORPHAN_EXIT_CODE = 1  # nobody reads it: the parent is gone
_GUARD = 'if __name__ == "__main__":'


def process_pool(workers: int) -> cf.ProcessPoolExecutor:
    """A ``ProcessPoolExecutor`` of ``workers`` spawned processes that exit when this process
    dies, even by SIGKILL.

    On Linux a worker gets SIGKILL the moment its parent dies (``PR_SET_PDEATHSIG``); on every
    platform a daemon thread in the worker checks its parent every 0.5 s and exits the worker
    when it has gone (its parent pid changed, or multiprocessing's parent sentinel closed).

    Linux ties ``PR_SET_PDEATHSIG`` to the *thread* that started the worker, and the pool
    starts workers on demand in the thread that calls ``submit``: submit from a thread that
    lives as long as the pool (the one that made it, typically).

    Raises:
        TypeError: ``workers`` is not an integer.
        ValueError: ``workers`` < 1.
    """
    if isinstance(workers, bool) or not isinstance(workers, int):
        raise TypeError(f"workers must be an integer, got {type(workers).__name__}")
    if workers < 1:
        raise ValueError(f"workers must be >= 1, got {workers}")
    return cf.ProcessPoolExecutor(max_workers=workers, mp_context=mp.get_context("spawn"),
                                  initializer=_die_with_parent, initargs=(os.getpid(),))


def _die_with_parent(parent_pid: int) -> None:
    """Worker initializer: exit when the process ``parent_pid`` (which started us) dies."""
    if sys.platform.startswith("linux"):
        _set_parent_death_signal(signal.SIGKILL)
    # the parent may have died before the prctl: then the signal never comes
    if os.getppid() != parent_pid:
        os._exit(_ORPHAN_EXIT_CODE)
    threading.Thread(target=_watch_parent, args=(parent_pid,), name="screwsim-parent-watch",
                     daemon=True).start()


def _set_parent_death_signal(sig: int) -> bool:
    """``prctl(PR_SET_PDEATHSIG, sig)``; False where libc or the call is not available."""
    import ctypes

    try:
        libc = ctypes.CDLL(None, use_errno=True)
        return libc.prctl(_PR_SET_PDEATHSIG, int(sig), 0, 0, 0) == 0
    except (OSError, AttributeError):
        return False


def _watch_parent(parent_pid: int) -> None:
    """Exit this process once its parent has gone (the fallback where no prctl exists)."""
    from multiprocessing.connection import wait

    parent = mp.parent_process()
    sentinel = getattr(parent, "sentinel", None)
    while True:
        if sentinel is not None:
            # readable (end-of-file) as soon as the parent dies; else a 0.5 s nap
            gone = bool(wait([sentinel], timeout=_PARENT_POLL_S))
        else:
            threading.Event().wait(_PARENT_POLL_S)
            gone = False
        if gone or os.getppid() != parent_pid:
            os._exit(_ORPHAN_EXIT_CODE)


def guard_main(where: str) -> None:
    """Refuse to start workers from a worker that is importing the main script.

    Call it first in a function that spawns workers (before it takes locks or writes files).
    Under ``spawn`` a worker runs the main script's top level again, as the module
    ``__mp_main__``; a call found on the stack inside that top-level code means the script
    starts workers without the ``__main__`` guard.

    Raises:
        RuntimeError: called from a script's top level being imported by a worker; the message
            says to move the call under ``if __name__ == "__main__":``.
    """
    frame = sys._getframe(1)
    while frame is not None:
        if frame.f_code.co_name == "<module>" and frame.f_globals.get("__name__") == "__mp_main__":
            script = frame.f_globals.get("__file__") or frame.f_code.co_filename
            raise RuntimeError(
                f"{where} with workers > 1 was called at the top level of the script {script} "
                f"(line {frame.f_lineno}): spawned worker processes import the script again, "
                f"which would run the call again in each of them. Put the call under "
                f"`{_GUARD}`.")
        frame = frame.f_back


def explain_broken_pool(exc: BaseException, where: str) -> RuntimeError:
    """The error to ``raise ... from exc`` when a pool broke (``BrokenProcessPool``): a worker
    died before returning a result. When ``where`` was called from the main script's top level
    outside ``if __name__ == "__main__":``, it says that is the likely cause (the workers could
    not import the script); else that the worker was killed or crashed."""
    message = f"{where}: a worker process died before returning a result ({exc})."
    call = _unguarded_script_line()
    if call is not None:
        script, line = call
        message += (f" The likely cause: {where} is called at the top level of the script "
                    f"{script} (line {line}) without `{_GUARD}`; spawned worker processes "
                    f"import the script again, so the call must go under that guard.")
    else:
        message += (" It was killed (out of memory, or by a signal) or crashed; its error "
                    "output, if any, is above.")
    return RuntimeError(message)


def _unguarded_script_line() -> tuple[str, int] | None:
    """(script, line) where the main script's top-level code is running now, if the main
    module is a script file and that line is not under a ``__name__ == "__main__"`` test;
    else None (no script, not from its top level, guarded, or its source is unreadable)."""
    main = sys.modules.get("__main__")
    script = getattr(main, "__file__", None)
    if script is None:
        return None
    frame = sys._getframe(1)
    while frame is not None and not (frame.f_code.co_name == "<module>"
                                     and frame.f_globals is main.__dict__):
        frame = frame.f_back
    if frame is None:
        return None
    line = frame.f_lineno
    try:
        with open(script, encoding="utf-8") as f:
            tree = ast.parse(f.read(), filename=script)
    except (OSError, SyntaxError, ValueError):
        return None
    for node in ast.walk(tree):
        if (isinstance(node, ast.If) and _is_main_test(node.test)
                and node.body[0].lineno <= line <= node.body[-1].end_lineno):
            return None
    return script, line


def _is_main_test(test: ast.expr) -> bool:
    """Is ``test`` ``__name__ == "__main__"`` (either way round)?"""
    if not (isinstance(test, ast.Compare) and len(test.ops) == 1
            and isinstance(test.ops[0], ast.Eq)):
        return False
    sides = [test.left, test.comparators[0]]
    names = [s for s in sides if isinstance(s, ast.Name) and s.id == "__name__"]
    consts = [s for s in sides if isinstance(s, ast.Constant) and s.value == "__main__"]
    return len(names) == 1 and len(consts) == 1
