"""The one exception type for bad user input."""


class InputError(ValueError):
    """Malformed input: the message names the column, row or key and what is allowed.

    The command line turns it into a one-line message on stderr and exit status 2.
    """
