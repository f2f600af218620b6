"""The thin bpy layer of AMR Stitch: each module registers its own classes."""

from . import (
    cli,
    dataset,
    engine,
    engine_panels,
    file_handler,
    handlers,
    look,
    ops_composite,
    ops_import,
    ops_render,
    ops_series,
    ops_settings,
    ops_view,
    ops_volume,
    panels,
    panels_table,
    prefs,
    properties,
    series_panel,
    series_steps,
)

# Registration order: property groups first (look is nested in properties), operators and
# panels after what they use, handlers once everything they call exists, CLI last.
_MODULES = (
    look,
    properties,
    series_steps,
    dataset,
    prefs,
    ops_import,
    ops_settings,
    ops_view,
    ops_render,
    ops_series,
    ops_volume,
    ops_composite,
    engine,
    panels,
    panels_table,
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
