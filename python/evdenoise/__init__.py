"""evdenoise: event-camera denoising, the learned model of Alkendi et al. and the classical filters.

Events are numpy structured arrays with fields ``t`` (microseconds), ``x``, ``y`` and ``p``, in
any order and integer width: tonic's ``(t, x, y, p)`` and Metavision's ``EventCD`` ``(x, y, p, t)``
arrays work as they are. An array of ``EVENT_DTYPE`` (what :func:`read` returns) goes to the
library without a copy; any other layout is gathered field by field.

    events = evdenoise.read("recording.aedat4")
    width, height = evdenoise.geometry("recording.aedat4")
    keep, score = evdenoise.Denoiser(width, height).decide(events)
    evdenoise.write("clean.aedat4", events[keep], geometry=(width, height))

read(path, geometry=None, format=None, time_unit=None, backwards=None, aedat4_stream=None,
     mat_index_base=None) -> array
    Every event of a file (any format evdenoise reads), with a ``label`` field when the file has
    labels. A file that is bad part-way raises FormatError, whose ``events`` hold what came before
    the fault, with ``file`` and ``offset`` saying where it is.

geometry(path, **reader_options) -> (width, height)

write(path, events, geometry=None, format=None)
    Writes events (and their ``label`` field, where the format holds labels) in the format the
    file name's extension names, or ``format``. ``geometry``: ``(width, height)`` or "WxH";
    default the smallest that holds every event.

Denoiser(width, height, model=None, filter=None, mode="batch", batch=256, threads=2, threshold=None)
    With neither model (a .safetensors path) nor filter (a spec such as "stcf:k=3,dt=2000"), the
    shipped model. One decision per event, in input order, whatever the mode, batch or threads.
    .decide(events) -> (keep, score)   a whole array (the stream goes on across calls)
    .push(events); .pull() -> (keep, score); .flush()   the streaming form
    .counts -> {"in", "kept", "removed", "invalid", "clamped"}
    Arrays with a missing field, an event outside the geometry or a time step back are refused
    with ValueError naming the event; nothing of such an array is pushed.
"""

from ._evdenoise import (  # noqa: F401
    EVENT_DTYPE,
    LABELLED_EVENT_DTYPE,
    Denoiser,
    FormatError,
    ModelError,
    geometry,
    read,
    shipped_model_path,
    write,
)

__all__ = ["EVENT_DTYPE", "LABELLED_EVENT_DTYPE", "Denoiser", "FormatError", "ModelError",
           "geometry", "read", "shipped_model_path", "write"]
