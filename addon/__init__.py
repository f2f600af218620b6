"""The thin bpy layer of AMR Stitch: each module registers its own classes."""

from . import (
    cli,
    dataset,
    engine,
    engine_panels,
    file_handler,
    handlers,
    ops_import,
    ops_render,
    ops_series,
    ops_settings,
    panels,
    prefs,
    properties,
    series_panel,
    series_steps,
)

# Registration order: properties first (operators and panels use them), panels after
# what they draw, handlers once everything they call exists, CLI last.
_MODULES = (
    properties,
    series_steps,
    dataset,
    prefs,
    ops_import,
    ops_settings,
    ops_render,
    ops_series,
    engine,
    panels,
    series_panel,
    engine_panels,
    file_handler,
    handlers,
    cli,
)


def register() -> None:
    for module in _MODULES:
        module.register()


def unregister() -> None:
    for module in reversed(_MODULES):
        module.unregister()
