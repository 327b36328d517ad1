"""Adding and removing the add-on's ``bpy.app.handlers`` callbacks, each
module's given as (handler list, callback) pairs."""


def add(pairs):
    for handlers, handler in pairs:
        handlers.append(handler)


def remove(pairs):
    """Remove those still there (a failed register may have added only some)."""
    for handlers, handler in pairs:
        if handler in handlers:
            handlers.remove(handler)
