"""Faults for the distributed tests, injected where a real one strikes: in
the worker process, while it unpacks its task. Each is a gains dict that
equals the real gains in the caller (so every check there passes) and
changes on unpickling in the worker. The tests register this module with
Ray's cloudpickle by value, so the workers need not import it."""

import os


class DieOnce(dict):
    """Gains whose first unpickling anywhere kills that process (``os._exit``,
    no cleanup: what a killed or OOM-reaped worker looks like to Ray); later
    ones give the gains. ``marker`` is created atomically by the one that dies."""

    def __init__(self, gains, marker):
        super().__init__(gains)
        self.marker = str(marker)

    def __reduce__(self):
        return (_die_once_then, (self.marker, dict(self)))


def _die_once_then(marker, gains):
    try:
        fd = os.open(marker, os.O_CREAT | os.O_EXCL | os.O_WRONLY)
    except FileExistsError:
        return gains
    os.write(fd, str(os.getpid()).encode())
    os.close(fd)
    os._exit(1)


class BadInWorker(dict):
    """Gains that gain an unknown key on unpickling, a line appended to ``log``
    per unpickling: a chunk that fails deterministically in the worker."""

    def __init__(self, gains, log):
        super().__init__(gains)
        self.log = str(log)

    def __reduce__(self):
        return (_bad_gains, (self.log, dict(self)))


def _bad_gains(log, gains):
    with open(log, "a") as f:
        f.write(f"{os.getpid()}\n")
    return {**gains, "no_such_gain": [1.0]}
