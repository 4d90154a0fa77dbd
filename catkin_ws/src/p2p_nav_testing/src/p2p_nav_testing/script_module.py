"""Import a script (a Python file without ``.py``) as a module, for its unit tests."""
import importlib.machinery
import importlib.util
import os


def load_script(path, name=None):
    """The module of the script at ``path``, executed once; ``name`` defaults to its file
    name. Its ``if __name__ == '__main__'`` block does not run."""
    name = name or os.path.basename(path)
    loader = importlib.machinery.SourceFileLoader(name, path)
    spec = importlib.util.spec_from_loader(name, loader)
    mod = importlib.util.module_from_spec(spec)
    loader.exec_module(mod)
    return mod
