"""A stand-in for the kernel library whose every function refuses its inputs, for the bindings' one answer
to a kernel that refuses what the plain-float code accepts (:func:`cdpr.native.raise_as_plain`)."""


class RefusingLibrary:
    """Each function of this library returns ``code`` (a kernel's error code), whatever it is given."""

    def __init__(self, code):
        self.code = code

    def __getitem__(self, name):
        return _Refusal(self.code)


class _Refusal:
    restype = None

    def __init__(self, code):
        self.code = code

    def __call__(self, *args):
        return self.code
