"""The toolkit's own error: bad user input, reported as one line (CLI exit code 2)."""


class KernelError(ValueError):
    """Bad input: a kernel, an expression, a file or an option that cannot be used.

    The message is one line that says what is wrong and how to fix it; the CLI prints
    it as ``error: <message>`` and exits with code 2.
    """
