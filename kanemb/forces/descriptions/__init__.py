"""The description layer of the general force families: one module per family with its parameter
table, channels, description class, `pack()` (instances -> named Model arrays) and `Family` record.

These modules import no numba: the model-file checker, the schema and the packing of a Model read
them without loading a kernel. Each family's kernels are in the module of the same name one level up
(`kanemb.forces.drag` for `kanemb.forces.descriptions.drag`), which re-exports these names, so the
old import paths keep working; the record names the kernels by "module:function" strings.
"""
