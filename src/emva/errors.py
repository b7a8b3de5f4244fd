"""Exceptions the command line turns into one error line and exit status 2."""


class EmvaInputError(ValueError):
    """Bad user input: a parameter, a data file, an option.

    The message is one line that names the offending key (or file) and says
    what is allowed, so the command line can print it as it is.
    """


class ParameterError(EmvaInputError):
    """A parameter file or override is invalid."""


class DataFileError(EmvaInputError):
    """A measured-data file cannot be used."""
