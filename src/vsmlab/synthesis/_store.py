"""The study store: every evaluation of a synthesis, kept in an Optuna study in SQLite as it finishes.

The study lives in ``DIR/study.db`` (Optuna's RDB storage on SQLite): each evaluation is one trial, written
in its own transaction when it is told, so a killed command loses only the trials in flight.  Those are left
``RUNNING`` in the database; the next run on the same folder marks them failed (``interrupted``), puts their
parameters first in the queue (Optuna's enqueued trials) and does not count them, so the study still ends
with the number of evaluations asked for, each stored once.  A study remembers its task's fingerprint and
seed: a folder holding a study of another task is an error, never mixed.

Optuna is imported here and in the driver only (the ``synthesis`` extra).
"""

from __future__ import annotations

import contextlib
import json
import logging
import math
import os
from dataclasses import replace

from ..errors import MissingDependencyError, OptionError
from ._evaluate import COMPLETE, FAILED, Evaluation
from ._task import Task

__all__ = ["STUDY_FILE", "STUDY_NAME", "StudyStore", "import_optuna", "quiet_optuna"]

#: The study's database in the output folder.
STUDY_FILE = "study.db"
#: The study's name inside it.
STUDY_NAME = "vsmlab-synthesis"
_LOCK_FILE = "study.lock"
#: The user attribute of a trial that holds its evaluation's record (one JSON object).
_RECORD = "vsmlab"


def import_optuna():
    """The ``optuna`` module, or a one-line :class:`~vsmlab.errors.MissingDependencyError` naming the extra."""
    try:
        import optuna
    except ImportError:
        raise MissingDependencyError('design synthesis needs Optuna: pip install "vsmlab[synthesis]"') from None
    return optuna


@contextlib.contextmanager
def quiet_optuna():
    """Optuna's INFO lines ("Trial 3 finished ...") off while inside; the logger's level is restored after."""
    logger = logging.getLogger("optuna")
    level = logger.level
    logger.setLevel(logging.WARNING)
    try:
        yield
    finally:
        logger.setLevel(level)


def _fast_commits(engine) -> None:
    """SQLite in write-ahead-log mode with ``synchronous = NORMAL``: a commit no longer waits for the disk
    (10-20 ms each on this machine), and a committed trial still survives the process being killed (only an
    operating-system crash could lose the last few)."""
    from sqlalchemy import event

    def pragmas(connection, _record):
        cur = connection.cursor()
        cur.execute("PRAGMA journal_mode=WAL")
        cur.execute("PRAGMA synchronous=NORMAL")
        cur.close()

    event.listen(engine, "connect", pragmas)
    engine.dispose()  # the connections opened while creating the schema get the pragmas too when reopened


class StudyStore:
    """An Optuna study of one task, in ``folder/study.db`` or in memory.

    Parameters
    ----------
    task : Task
    folder : str or None
        The output folder (created if missing); None keeps the study in memory (nothing survives).
    seed : int or None
        The seed of a new study; a stored study keeps its own unless one is given.
    resume : bool, optional
        Require a stored study (``--resume``).

    Raises
    ------
    OptionError
        If the folder holds a study of another task, another synthesis runs on it, or ``resume`` finds none.
    MissingDependencyError
        Without Optuna.
    """

    def __init__(self, task: Task, folder, seed, *, resume: bool = False):
        optuna = import_optuna()
        self.task = task
        self.folder = None if folder is None else os.fspath(folder)
        self._lock = None
        with quiet_optuna():
            if self.folder is None:
                if resume:
                    raise OptionError("resume needs an output folder that holds a study")
                self.storage = optuna.storages.InMemoryStorage()
            else:
                if os.path.exists(self.folder) and not os.path.isdir(self.folder):
                    raise OptionError(f"--output {self.folder!r} is a file; give a folder for the study and its "
                                      "outputs")
                db = os.path.join(self.folder, STUDY_FILE)
                if resume and not os.path.exists(db):
                    raise OptionError(f"--resume: {self.folder!r} holds no study ({STUDY_FILE}); run without "
                                      "--resume to start one")
                try:
                    os.makedirs(self.folder, exist_ok=True)
                except OSError as exc:
                    raise OptionError(f"cannot create the output folder {self.folder!r}: {exc.strerror}") from None
                self._take_lock()
                self.storage = optuna.storages.RDBStorage(
                    f"sqlite:///{os.path.abspath(db)}", engine_kwargs={"connect_args": {"timeout": 60}})
                _fast_commits(self.storage.engine)
            names = [s.study_name for s in optuna.get_all_study_summaries(self.storage)]
            self.new = STUDY_NAME not in names
            if self.new:
                study = optuna.create_study(storage=self.storage, study_name=STUDY_NAME,
                                            directions=[g.optuna_direction for g in task.objectives])
                study.set_user_attr("fingerprint", task.fingerprint())
                study.set_user_attr("task", task.name)
                study.set_user_attr("objectives", [g.label for g in task.objectives])
                if seed is None:
                    import secrets
                    seed = secrets.randbelow(2 ** 31)
                study.set_user_attr("seed", int(seed))
            else:
                study = optuna.load_study(study_name=STUDY_NAME, storage=self.storage)
                stored = study.user_attrs.get("fingerprint")
                if stored != task.fingerprint():
                    self.close()
                    raise OptionError(
                        f"{self.folder} holds a study of another task ({study.user_attrs.get('task')!r}, "
                        f"fingerprint {stored}, this task's {task.fingerprint()}): give another --output, or "
                        "remove the folder to start again")
                if seed is None:
                    seed = study.user_attrs.get("seed", 0)
        self.seed = int(seed)
        self._optuna = optuna

    def _take_lock(self):
        try:
            import fcntl
        except ImportError:  # pragma: no cover - not on Linux or macOS: no lock
            return
        fh = open(os.path.join(self.folder, _LOCK_FILE), "a")
        try:
            fcntl.flock(fh, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            fh.close()
            raise OptionError(f"another vsmlab synthesize runs on {self.folder!r}; wait for it or give another "
                              "--output") from None
        self._lock = fh

    def close(self) -> None:
        """Release the folder's lock and the database connection."""
        if getattr(self, "storage", None) is not None and hasattr(self.storage, "remove_session"):
            self.storage.remove_session()
            if hasattr(self.storage, "engine"):
                self.storage.engine.dispose()
        if self._lock is not None:
            self._lock.close()
            self._lock = None

    def study(self, sampler):
        """The Optuna study with ``sampler``."""
        with quiet_optuna():
            return self._optuna.load_study(study_name=STUDY_NAME, storage=self.storage, sampler=sampler)

    # -- reading ------------------------------------------------------------------------------------
    def _trials(self):
        with quiet_optuna():
            study = self._optuna.load_study(study_name=STUDY_NAME, storage=self.storage)
            return study.get_trials(deepcopy=False)

    def recover(self) -> int:
        """Mark the trials a killed run left ``RUNNING`` as interrupted and queue their parameters again.

        Returns
        -------
        int
            How many were recovered.
        """
        TrialState = self._optuna.trial.TrialState
        stale = [t for t in self._trials() if t.state == TrialState.RUNNING]
        if not stale:
            return 0
        with quiet_optuna():
            study = self._optuna.load_study(study_name=STUDY_NAME, storage=self.storage)
            for t in stale:
                self.storage.set_trial_user_attr(t._trial_id, "interrupted", True)
                study.tell(t.number, state=TrialState.FAIL, skip_if_finished=True)
            for t in stale:
                if t.params:
                    study.enqueue_trial(dict(t.params), skip_if_exists=False)
        return len(stale)

    def evaluations(self) -> tuple:
        """The finished evaluations (complete or failed with a reason), by trial number.

        Returns
        -------
        tuple of Evaluation
            Each with its trial ``number``; interrupted trials and those still running are left out.
        """
        TrialState = self._optuna.trial.TrialState
        out = []
        for t in self._trials():
            a = t.user_attrs.get(_RECORD)
            if a is None or t.user_attrs.get("interrupted"):
                continue
            if t.state == TrialState.COMPLETE:
                state = COMPLETE
            elif t.state == TrialState.FAIL:
                state = FAILED
            else:
                continue
            sol = a.get("solution")
            out.append(Evaluation(
                dict(a.get("params", t.params)), a.get("design", ""), state, a.get("reason", ""),
                None if not sol else tuple(int(s) for s in sol.split("-")),
                tuple(t.values) if state == COMPLETE else (),
                {k: (None if v is None else float(v)) for k, v in a.get("quantities", {}).items()},
                tuple(a.get("violation", ())), int(a.get("points", 0)), float(a.get("seconds", 0.0)),
                a.get("worker", ""), number=t.number))
        return tuple(out)

    def interrupted(self) -> int:
        """Trials lost in flight by killed runs (recovered, not counted)."""
        return sum(bool(t.user_attrs.get("interrupted")) for t in self._trials())

    # -- writing ------------------------------------------------------------------------------------
    def tell(self, study, trial, ev: Evaluation) -> Evaluation:
        """Store one finished evaluation (its own transaction) and return it with its trial number."""
        TrialState = self._optuna.trial.TrialState
        if ev.state == COMPLETE and not all(math.isfinite(v) for v in ev.values):
            ev = replace(ev, state=FAILED, reason="an objective is not finite", values=())  # Optuna cannot take it
        record = {"design": ev.design, "params": dict(ev.params), "reason": ev.reason,
                  "solution": "" if ev.solution is None else "-".join(str(s) for s in ev.solution),
                  "quantities": ev.quantities, "violation": list(ev.violation), "points": ev.points,
                  "seconds": ev.seconds, "worker": ev.worker}
        with quiet_optuna():
            trial.set_user_attr(_RECORD, json.loads(json.dumps(record)))  # one write: the whole record
            if ev.state == COMPLETE:
                for g, v in zip(self.task.constraints, ev.violation):
                    trial.set_constraint(g.label, float(v))
                study.tell(trial, list(ev.values))
            else:
                study.tell(trial, state=TrialState.FAIL)
        return replace(ev, number=trial.number)

    def get_attr(self, key, default=None):
        """A study-level stored value (e.g. the paper designs' evaluations)."""
        with quiet_optuna():
            study = self._optuna.load_study(study_name=STUDY_NAME, storage=self.storage)
            return study.user_attrs.get(key, default)

    def set_attr(self, key, value) -> None:
        """Store a study-level value (JSON)."""
        with quiet_optuna():
            study = self._optuna.load_study(study_name=STUDY_NAME, storage=self.storage)
            study.set_user_attr(key, json.loads(json.dumps(value)))
