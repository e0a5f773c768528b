"""The errors of the reward client: one base class, and the server's refusal reasons."""

from __future__ import annotations

#: ``RewardReason`` codes and their names, as the Rust side spells them.
REASONS = {
    0: "none",
    1: "wire_version",
    2: "dims",
    3: "empty",
    4: "too_many",
    5: "non_finite",
    6: "payload_length",
    7: "internal",
}
_REASON_TEXT = {
    "wire_version": "the header's wire version is not the server's",
    "dims": "obs_dim or act_dim differ from the ensemble's",
    "empty": "count is 0",
    "too_many": "count is above the server's --max-pairs",
    "non_finite": "a value is NaN or infinite",
    "payload_length": "the payload length does not match the header",
    "internal": "the server failed internally (see its log)",
}


class RewardError(Exception):
    """A query failed (bus setup, iceoryx2 call, or bad input)."""


class RewardRefused(RewardError):
    """The server answered with an error status; ``reason`` is its name (``dims``...)."""

    def __init__(self, code: int):
        self.code = code
        self.reason = REASONS.get(code, "internal")
        super().__init__(
            f"the reward server refused the request: {self.reason} "
            f"({_REASON_TEXT.get(self.reason, 'unknown reason code %d' % code)})"
        )


class RewardTimeout(RewardError):
    """No response within the timeout (no server, or it died or is restarting)."""
