"""Operators of the add-on: thin wrappers that check the context, call the
core, report what happened (``self.report``) and return."""

from . import (
    analysis,
    authoring,
    bake,
    engine,
    evolution,
    examples,
    mirror,
    mjcf_import,
    model_files,
    muscles,
    render,
    undo,
)

# In registration order (the add-on's __init__.py registers them, each with its
# own register(), and unregisters them in reverse); problems.py, session.py and
# app_handlers.py are shared helpers, not operators; undo.py registers the undo
# handlers.
_modules = (undo, engine, authoring, muscles, mirror, model_files, mjcf_import, evolution, bake,
            render, examples, analysis)

classes = tuple(cls for module in _modules for cls in module.classes)

# every undoable operator leaves an undo step in background mode too (undo.py)
undo.record_undoable(classes)
