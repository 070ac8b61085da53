"""Static archetypes as the payload of the writer's ARROW message: one arrow record batch of
one row, a column per (entity, component), tagged with rerun's metadata; the writer turns it
into a static chunk per entity (`Chunk.from_record_batch(..., index=None)`). Encoded once, as
the session is set up."""

from __future__ import annotations

from collections.abc import Iterable

import pyarrow as pa

from teleop.scene.static import Item


def static_batch(items: Iterable[Item]) -> pa.RecordBatch | None:
    """The items' components, one row; None when there are none."""
    fields, arrays = [], []
    for entity, archetypes in items:
        path = "/" + entity.strip("/")
        for archetype in archetypes:
            for batch in archetype.as_component_batches():
                descriptor = batch.component_descriptor()
                values = batch.as_arrow_array()
                column = pa.ListArray.from_arrays(pa.array([0, len(values)], pa.int32()), values)
                metadata = {
                    "rerun:kind": "data",
                    "rerun:entity_path": path,
                    "rerun:archetype": descriptor.archetype or "",
                    "rerun:component": descriptor.component,
                    "rerun:component_type": descriptor.component_type or "",
                }
                fields.append(pa.field(f"{path}:{descriptor.component}", column.type, metadata=metadata))
                arrays.append(column)
    if not arrays:
        return None
    return pa.RecordBatch.from_arrays(arrays, schema=pa.schema(fields))


def ipc_stream(batch: pa.RecordBatch) -> bytes:
    sink = pa.BufferOutputStream()
    with pa.ipc.new_stream(sink, batch.schema) as writer:
        writer.write_batch(batch)
    return sink.getvalue().to_pybytes()
