"""The thin bpy layer of AMR Stitch: each module registers its own classes."""

from . import (
    cli,
    dataset,
    look,
    ops_import,
    ops_render,
    ops_settings,
    ops_view,
    panels,
    panels_table,
    properties,
)

# Registration order: property groups first (look is nested in properties), CLI last.
_MODULES = (look, properties, dataset, ops_import, ops_settings, ops_view, ops_render, panels,
            panels_table, cli)  # fmt: skip


def register() -> None:
    for module in _MODULES:
        module.register()


def unregister() -> None:
    for module in reversed(_MODULES):
        module.unregister()
