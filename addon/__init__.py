"""The thin bpy layer of AMR Stitch: each module registers its own classes."""

from . import (
    cli,
    dataset,
    ops_composite,
    ops_import,
    ops_render,
    ops_settings,
    ops_volume,
    panels,
    properties,
)

# Registration order: properties first (operators and panels use them), CLI last.
_MODULES = (
    properties,
    dataset,
    ops_import,
    ops_settings,
    ops_render,
    ops_volume,
    ops_composite,
    panels,
    cli,
)


def register() -> None:
    for module in _MODULES:
        module.register()


def unregister() -> None:
    for module in reversed(_MODULES):
        module.unregister()
