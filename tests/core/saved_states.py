"""An optimizer's state saved and read back as a checkpoint does it."""

import io
import json

import numpy as np


def roundtrip(optimizer):
    """`optimizer` restored from its state_dict() through JSON text and an
    .npz file, as a checkpoint does."""
    meta, arrays = optimizer.state_dict()
    text = json.dumps(meta, allow_nan=False)
    buffer = io.BytesIO()
    np.savez(buffer, **arrays)
    buffer.seek(0)
    with np.load(buffer, allow_pickle=False) as loaded:
        return type(optimizer).from_state_dict(json.loads(text), dict(loaded))
