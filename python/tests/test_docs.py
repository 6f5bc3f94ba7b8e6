import inspect

import formpursuit as fp


def test_every_public_function_and_method_has_a_docstring():
    missing = []
    for name in fp.__all__:
        obj = getattr(fp, name)
        if not (obj.__doc__ or "").strip():
            missing.append(name)
        if inspect.isclass(obj) and obj.__module__.startswith("formpursuit"):
            for attr, member in vars(obj).items():
                if attr.startswith("_"):
                    continue
                f = member.__func__ if isinstance(member, (classmethod, staticmethod)) else member
                if (inspect.isfunction(f) or isinstance(f, property)) and not (f.__doc__ or "").strip():
                    missing.append(f"{name}.{attr}")
    assert missing == []


def test_function_docstrings_name_the_options_and_defaults():
    for f in (fp.analyze, fp.simulate, fp.robust, fp.sweep, fp.montecarlo, fp.generate):
        doc = f.__doc__
        for p in inspect.signature(f).parameters:
            if p != "scenario":
                assert p in doc, f"{f.__name__}: option {p} is not documented"
    assert "default" in fp.simulate.__doc__ and "(m)" in fp.Run.__doc__
