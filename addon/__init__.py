"""The thin bpy layer of AMR Stitch (placeholder while the modules land)."""


def register() -> None:
    pass


def unregister() -> None:
    pass
