"""Errors raised for bad input and for outputs that cannot be written: the CLI prints their message and exits 2."""


def shown(value: object, limit: int = 200) -> str:
    """``repr(value)`` cut to ``limit`` characters: a message names what it got without echoing a whole input."""
    text = repr(value)
    return text if len(text) <= limit else f"{text[:limit]}... ({len(text) - limit} more characters)"


class InputError(ValueError):
    """Bad input (file, parameter, argument). The message names the file/line or key and what was expected."""


class OutputError(InputError):
    """An output that cannot be written (a full or read-only disk, no permission, a file in the way).

    Raised by the atomic writers of ``socialnav.io`` naming the artifact, not its temporary; the
    CLI prints it like an input error (one line, exit 2), and nothing half-written stays behind.
    """


class ToolError(InputError):
    """An external program a command runs is missing or failed for want of something on this machine (the
    Rerun viewer without a Vulkan driver, say). The message says what to install; the CLI prints it like an
    input error (one line, exit 2)."""
