"""What a deputy's commands printed, read back from their logs for PM_OUTPUT (procman's deputy
sends its commands' console output there; ours reads the log files the output already goes to).

Bounded: each read takes at most ``limit`` bytes of UTF-8 text for one command, the rest waits
for the next read, so a command printing megabytes can neither flood the bus nor hold up the
deputy's loop.  A command more than MAX_BACKLOG_BYTES behind is skipped to the last
KEEP_BYTES of its log (from a line's start) and the text says so: its latest lines, often the
ones that matter, still come; the log on the deputy keeps everything.  Bytes that are not UTF-8 become
U+FFFD (so do NUL bytes: C readers of an LCM string stop at the first NUL); a character split
over two reads is decoded once both halves are in."""

import codecs
import os

MAX_TEXT_BYTES = 32 * 1024            # one command's text in one output_t (UTF-8 bytes)
MAX_MESSAGE_TEXT_BYTES = 128 * 1024   # all commands' text in one output_t
MAX_BACKLOG_BYTES = 4 * 1024 * 1024   # further behind (~13 s at 10 Hz): skip ...
KEEP_BYTES = 64 * 1024                # ... to this much before the end


def utf8_prefix(data, limit):
    """(head, rest) of UTF-8 bytes ``data`` with len(head) <= limit, cut between characters."""
    if len(data) <= limit:
        return data, b""
    cut = limit
    while cut > 0 and (data[cut] & 0xC0) == 0x80:
        cut -= 1
    return data[:cut], data[cut:]


class LogTail:
    """The part of one command's log file not yet sent."""

    def __init__(self, command_id, path, max_backlog=MAX_BACKLOG_BYTES, keep=KEEP_BYTES):
        self.command_id = command_id
        self.path = path
        self.max_backlog = max_backlog
        self.keep = min(keep, max_backlog)
        self.offset = 0                 # bytes of the file read so far
        self.decoder = codecs.getincrementaldecoder("utf-8")(errors="replace")
        self.pending = b""              # decoded text (as UTF-8) not sent yet
        self.sent_bytes = 0
        self.skipped_bytes = 0
        self.error = None               # the last read error (text), None when reading works
        self.error_said = None          # the error the deputy last said

    def take(self, limit=MAX_TEXT_BYTES, final=False):
        """Up to ``limit`` bytes (UTF-8) of what the log gained since the last take, as str.
        ``final``: the log will not grow any more (an incomplete last character is sent as
        U+FFFD instead of waiting for the rest of it)."""
        if len(self.pending) < limit:
            self._read(limit - len(self.pending), final)
        head, self.pending = utf8_prefix(self.pending, limit)
        self.sent_bytes += len(head)
        return head.decode("utf-8")

    def behind(self):
        """True while the log holds text not taken yet (or bytes not read yet)."""
        if self.pending:
            return True
        try:
            return os.stat(self.path).st_size > self.offset
        except OSError:
            return False

    def _read(self, want, final):
        try:
            with open(self.path, "rb") as stream:
                size = os.fstat(stream.fileno()).st_size
                if size < self.offset:     # the file was replaced or cut: from its start
                    self._note(f"log shrank from {self.offset} to {size} bytes; reading it "
                               "again from its start")
                    self.offset = 0
                    self.decoder.reset()
                if size - self.offset > self.max_backlog:
                    keep_from = size - self.keep
                    stream.seek(keep_from)
                    newline = stream.read(self.keep).find(b"\n")
                    start = keep_from + newline + 1 if newline >= 0 else keep_from
                    skipped = start - self.offset
                    self.skipped_bytes += skipped
                    self.offset = start
                    self.decoder.reset()
                    self._note(f"{skipped} bytes of output skipped (more than "
                               f"{self.max_backlog} bytes behind); the log on the deputy has "
                               "them")
                stream.seek(self.offset)
                raw = stream.read(want)
        except FileNotFoundError:
            return                         # not started yet
        except OSError as error:
            self.error = f"{self.path}: {error.strerror or error}"
            return
        self.error = None
        self.offset += len(raw)
        text = self.decoder.decode(raw, final and self.offset >= size)
        self.pending += text.replace("\0", "\ufffd").encode("utf-8")

    def _note(self, words):
        self.pending += f"\n[aurora-launch deputy: {words}]\n".encode("utf-8")


def batch(tails, start=0, per_command=MAX_TEXT_BYTES, per_message=MAX_MESSAGE_TEXT_BYTES,
          final=False):
    """[(command_id, text)] for one output_t: each tail's new text, at most ``per_command``
    bytes each and ``per_message`` in all, the tails taken from index ``start`` on (rotated
    by the caller so that no command starves the others)."""
    out, budget = [], per_message
    count = len(tails)
    for i in range(count):
        if budget <= 0:
            break
        tail = tails[(start + i) % count]
        text = tail.take(min(per_command, budget), final=final)
        if text:
            out.append((tail.command_id, text))
            budget -= len(text.encode("utf-8"))
    return out
