"""Sidebar > AMR > Dataset > Level Table: what each level holds (the scientist's view).

The numbers are computed at import from the headers (amrstitch.defaults.level_table)
and kept on the collection, so drawing never touches the data.
"""

import bpy
from bpy.app.translations import pgettext_iface as iface_

from .panels import _AMRPanel

KEY_TABLE = "amr_level_table"
_COLUMNS = ("boxes", "cells", "dx", "ratio", "coverage")


def store_table(coll: bpy.types.Collection, rows: list[dict]) -> None:
    """Keep the level table on the collection (plain custom properties)."""
    coll[KEY_TABLE] = {
        "boxes": [int(r["boxes"]) for r in rows],
        "cells": [int(r["cells"]) for r in rows],
        "dx": [float(r["dx"][0]) for r in rows],
        "ratio": [int(r["ratio"]) for r in rows],
        "coverage": [float(r["coverage"]) for r in rows],
    }


def table_text(coll: bpy.types.Collection) -> list[tuple[str, ...]]:
    """The table's rows as text: a header, then one row per level."""
    table = coll.get(KEY_TABLE)
    if table is None:
        return []
    rows = [tuple(iface_(h) for h in ("Level", "Boxes", "Cells", "dx", "Ratio", "Covers"))]
    for lev in range(len(table["boxes"])):
        rows.append(
            (
                f"L{lev}",
                f"{table['boxes'][lev]:,}",
                f"{table['cells'][lev]:,}",
                f"{table['dx'][lev]:.4g}",
                "-" if lev == 0 else f"{table['ratio'][lev]}",
                f"{100.0 * table['coverage'][lev]:.3g} %",
            )
        )
    return rows


class VIEW3D_PT_amr_level_table(_AMRPanel, bpy.types.Panel):
    bl_label = "Level Table"
    bl_parent_id = "VIEW3D_PT_amr_dataset"
    bl_options = {"DEFAULT_CLOSED"}

    def draw(self, context: bpy.types.Context) -> None:
        from .render_job import active_dataset

        rows = table_text(active_dataset(context.scene))
        if not rows:
            self.layout.label(text="No level table (re-import the dataset)", icon="INFO")
            return
        grid = self.layout.grid_flow(row_major=True, columns=len(rows[0]), even_columns=False)
        for row in rows:
            for cell in row:
                grid.label(text=cell, translate=False)


def register() -> None:
    bpy.utils.register_class(VIEW3D_PT_amr_level_table)


def unregister() -> None:
    bpy.utils.unregister_class(VIEW3D_PT_amr_level_table)
