"""Input and output that every layer may use: atomic file writes, the settings TOML
file, progress bars (tqdm), the text and markdown table formatter.
"""

from spaceslew._exports import lazy_exports

_EXPORTS = {
    "staged_file": "spaceslew.io.atomic",
    "load_settings": "spaceslew.io.settings_file",
    "read_toml": "spaceslew.io.toml_file",
    "settings_toml": "spaceslew.io.settings_file",
    "format_table": "spaceslew.io.table",
    "progress_bar": "spaceslew.io.progress",
    "simulated_time_bar": "spaceslew.io.progress",
}

__all__ = sorted(_EXPORTS)
__getattr__ = lazy_exports(__name__, _EXPORTS)
