"""The one exception type for bad user input."""


class InputError(ValueError):
    """Malformed input: the message names the parameter, column, row or key and what is allowed.

    A function's parameter or a configuration's field is named in backticks, as in
    ``"`alpha`: 1.5 is not between 0 and 1"``; the command line puts the option's flag there
    (``--alpha``), prints the message on one line of stderr and exits with status 2.
    """
