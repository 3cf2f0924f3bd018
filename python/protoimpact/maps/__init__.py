"""The outcome maps beyond the paper (docs/maps.md): per-line results of the planes' sweeps
(:mod:`.lines`), their collection into docs/maps/ (:mod:`.collect`), the resolution comparison
(:mod:`.compare`), run counts and time estimates (:mod:`.estimate`) and the document (:mod:`.render`).
The planes themselves are sweeps: :mod:`protoimpact.sweep.planes`."""
