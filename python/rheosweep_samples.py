"""The `samples` table of a rheosweep database for Python's sqlite3 module (and pandas).

rheosweep keeps time series compressed; the `samples` virtual table decodes them and is
provided by the SQLite extension rheosweep_series.so. Debian's Python cannot load SQLite
extensions itself (no Connection.enable_load_extension), so enable() registers the extension
with the SQLite library Python uses, for every connection opened afterwards:

    import sqlite3, rheosweep_samples
    rheosweep_samples.enable()
    rows = sqlite3.connect("run.db").execute("SELECT step, mu FROM samples WHERE job_id = ?", (j,))
    # pandas: pandas.read_sql("SELECT * FROM samples WHERE job_id = 'x'", sqlite3.connect(db))
"""
import ctypes
import ctypes.util
import os

_enabled = False


def extension_path():
    """rheosweep_series.so: $RHEOSWEEP_SERIES_EXTENSION, else beside this file."""
    env = os.environ.get("RHEOSWEEP_SERIES_EXTENSION")
    if env:
        return env
    return os.path.join(os.path.dirname(os.path.abspath(__file__)), "rheosweep_series.so")


def enable(path=None):
    """Makes every sqlite3 connection opened from now on know the `samples` table."""
    global _enabled
    if _enabled:
        return
    sqlite = ctypes.CDLL(ctypes.util.find_library("sqlite3"))
    extension = ctypes.CDLL(path or extension_path())
    entry = ctypes.cast(extension.sqlite3_rheosweepseries_init, ctypes.c_void_p)
    rc = sqlite.sqlite3_auto_extension(entry)
    if rc != 0:
        raise OSError(f"sqlite3_auto_extension failed with code {rc}")
    _enabled = True
