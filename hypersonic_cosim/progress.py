"""Progress of long work on standard error: a tqdm bar on a terminal, else a plain line every ~5 s.

A log (stderr redirected to a file, a CI job) gets a few readable lines instead of a bar's carriage
returns; nothing is written in the first 5 s, so a short command's standard error holds only its message.
tqdm is imported only for a terminal (it costs ~60 ms).
"""
import sys
import time

#: seconds between two plain lines
PLAIN_EVERY = 5.0


def duration(seconds):
    """A rounded duration for a plain line: "8 s", "3 min 20 s", "1 h 05 min"."""
    seconds = round(seconds)
    if seconds < 60:
        return f"{seconds} s"
    if seconds < 3600:
        return f"{seconds // 60} min {seconds % 60:02d} s"
    return f"{seconds // 3600} h {seconds % 3600 // 60:02d} min"


class Progress:
    """``total`` units of work (``initial`` already done before this process started).

    :meth:`update` takes the count done so far; ``line(done, eta)`` makes a plain line's text (``eta`` in s,
    None until something was done here); ``bar`` holds tqdm's options for a terminal.
    """

    def __init__(self, total, line, initial=0, stream=None, every=PLAIN_EVERY, **bar):
        self.total, self.initial, self.done, self.line, self.every = total, initial, initial, line, every
        self.stream = stream or sys.stderr
        self.start = self.last = time.monotonic()
        self._bar = None
        if self.stream.isatty():
            from tqdm import tqdm
            self._bar = tqdm(total=total, initial=initial, file=self.stream, dynamic_ncols=True, **bar)

    def eta(self):
        """Seconds to go at the rate of this process so far; None before the first unit."""
        made = self.done - self.initial
        if made <= 0:
            return None
        return (self.total - self.done) * (time.monotonic() - self.start) / made

    def update(self, done, postfix=None):
        self.done = done
        if self._bar is not None:
            if postfix is not None:
                self._bar.set_postfix_str(postfix, refresh=False)
            self._bar.update(done - self._bar.n)
            return
        now = time.monotonic()
        if now - self.last >= self.every and done < self.total:
            self.last = now
            self.stream.write(self.line(done, self.eta()) + "\n")
            self.stream.flush()

    def close(self):
        """End the bar's line (a terminal): the messages after it start on their own line."""
        if self._bar is not None:
            self._bar.close()
            self._bar = None


def percent_eta(done, total, eta):
    """ "20 %, ETA 8 s" (the ETA once known)."""
    text = f"{100 * done / total:.0f} %"
    return text if eta is None else f"{text}, ETA {duration(eta)}"
