"""The one base of every error the physics core raises, so that a caller catches ``cdpr``'s errors as one."""


class CDPRError(Exception):
    """A robot description, pose, trajectory or model state that the physics cannot use; the message
    says which and why."""
