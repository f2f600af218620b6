# SPDX-License-Identifier: GPL-3.0-or-later
"""AMR Stitch: Blender's entry point hands over to the add-on package."""

from .addon import register, unregister

__all__ = ["register", "unregister"]
