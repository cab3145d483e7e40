"""Time units of header stamps: every stamp in the project is integer nanoseconds since the epoch."""

#: Nanoseconds per second (stamps are ``int`` ns; durations in names end in ``_s`` or ``_ns``).
NS_PER_S = 1_000_000_000
