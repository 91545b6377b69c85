"""The names ``ernest render-sequence`` offers, apart from the code that uses them (so the
command line is built without importing the renderers)."""

#: difficulty -> (renderer preset, hide a small part in the last frame)
DIFFICULTIES = {"easy": ("easy", False), "medium": ("medium", False), "hard": ("hard", False),
                "hidden": ("easy", True), "hidden-medium": ("medium", True)}
RENDERERS = ("flat", "photo")
