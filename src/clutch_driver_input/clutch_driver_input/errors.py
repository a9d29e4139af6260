"""The one exception of the profile loader."""


class ProfileError(ValueError):
    """A profile or pedal-curve file that cannot be played.

    Attributes: ``path`` (the file as given), ``line`` (1-based line of the problem, or
    None when the file could not be read at all) and ``problem`` (what is wrong, in words).
    ``str(error)`` is ``"path:line: problem"``, the form compilers use, so editors jump to it.
    """

    def __init__(self, path, line, problem):
        self.path = str(path)
        self.line = line
        self.problem = problem
        where = self.path if line is None else f'{self.path}:{line}'
        super().__init__(f'{where}: {problem}')
