"""The explorer's exports: the map as PNG (drawn in the browser), netCDF or zipped Zarr, and
the clicked cell's trajectory as CSV or JSON.

:class:`ExportPanel` is a mixin of :class:`tetherdyn.explore.app.Explorer`: it reads the map
(``ds``), the trajectory (``result``) and the map figure (``fig``).
"""

from __future__ import annotations

import io as _io
import json
import shutil
import tempfile
import zipfile
from pathlib import Path
from typing import Any

import panel as pn

#: The PNG's pixels per CSS pixel of the map figure (780 x 500 on the page: 2340 x 1500).
PNG_SCALE = 3


class ExportPanel:
    """The downloads of one session (a mixin of :class:`~tetherdyn.explore.app.Explorer`).

    Examples
    --------
    >>> from tetherdyn.explore.app import Explorer
    >>> from tetherdyn.explore.exports import ExportPanel
    >>> issubclass(Explorer, ExportPanel)
    True
    """

    def _build_exports(self) -> None:
        fd = pn.widgets.FileDownload
        self.dl_nc = fd(callback=self._map_nc, filename="retrieval_map.nc",
                        label="map .nc", button_type="light", css_classes=["td-dl-nc"])
        self.dl_zarr = fd(callback=self._map_zarr, filename="retrieval_map.zarr.zip",
                          label="map .zarr (zip)", button_type="light")
        self.dl_csv = fd(callback=self._traj_csv, filename="trajectory.csv",
                         label="trajectory .csv", button_type="light",
                         css_classes=["td-dl-csv"])
        self.dl_json = fd(callback=self._traj_json, filename="trajectory.json",
                          label="trajectory .json", button_type="light")
        for dl in (self.dl_csv, self.dl_json):  # enabled once a cell has been clicked
            dl.disabled = True
        self.w_png = pn.widgets.Button(name="map .png", button_type="light",
                                       css_classes=["td-dl-png"])
        # The PNG is drawn by Bokeh, in the browser, of the view as shown (legend and colour
        # bar whole: they sit in the figure's side panels), at PNG_SCALE pixels per CSS
        # pixel: Bokeh draws at the device's pixel ratio, so that is PNG_SCALE meanwhile.
        self.w_png.js_on_click(args={"fig": self.fig, "scale": PNG_SCALE}, code="""
            const view = Bokeh.index.get_one(fig);
            const own = Object.getOwnPropertyDescriptor(window, 'devicePixelRatio');
            Object.defineProperty(window, 'devicePixelRatio', {value: scale,
                                                               configurable: true});
            let layer;
            try { layer = view.export('png', true); } finally {
              if (own) { Object.defineProperty(window, 'devicePixelRatio', own); }
              else { delete window.devicePixelRatio; }
            }
            layer.to_blob().then((blob) => {
              const a = document.createElement('a');
              a.href = URL.createObjectURL(blob);
              a.download = 'tetherdyn_map.png';
              document.body.appendChild(a); a.click(); a.remove();
            });""")

    def _current_map(self) -> Any:
        if self.ds is None:
            raise ValueError("no map yet")
        ds = self.ds.copy()
        ds.attrs = {k: (int(v) if isinstance(v, bool) else
                        ("none" if v is None else (json.dumps(v) if isinstance(v, (list, dict))
                                                   else v)))
                    for k, v in ds.attrs.items()}
        return ds

    def _map_nc(self) -> _io.BytesIO:
        from tetherdyn.files.atomic import write_dataset

        with tempfile.TemporaryDirectory() as tmp:  # the CLI's writer: CF flags, no fills
            path = Path(tmp) / "map.nc"
            write_dataset(self._current_map(), path)
            return _io.BytesIO(path.read_bytes())

    def _map_zarr(self) -> _io.BytesIO:
        with tempfile.TemporaryDirectory() as tmp:
            from tetherdyn.files.atomic import write_dataset

            root = Path(tmp) / "map.zarr"
            write_dataset(self._current_map(), root)  # booleans as CF flags, as every file's
            buf = _io.BytesIO()
            with zipfile.ZipFile(buf, "w", zipfile.ZIP_DEFLATED) as zf:
                for f in sorted(root.rglob("*")):
                    if f.is_file():
                        zf.write(f, f.relative_to(root).as_posix())
            shutil.rmtree(root, ignore_errors=True)
        buf.seek(0)
        return buf

    def _traj_csv(self) -> _io.BytesIO:
        from tetherdyn.files.series import write_series

        if self.result is None:
            raise ValueError("click a cell first")
        series = getattr(self.result, "series", None)
        if series is not None:  # a controlled run: its accepted steps, as simulate --control
            import numpy as np

            from tetherdyn.maps.control import SERIES

            buf = _io.StringIO()
            buf.write(f"# tetherdyn explore: a {self.result.control} controlled retrieval, "
                      "accepted integrator steps\n# units: tau 1 (Omega t), theta rad, omega "
                      "rad per unit tau, length 1 (L / L_i), rate 1 (dL~/dtau), tension 1 "
                      "(T / (m_bar Omega^2 L_i))\n" + ",".join(SERIES) + "\n")
            np.savetxt(buf, np.column_stack([series[k] for k in SERIES]), delimiter=",",
                       fmt="%.12g")
            return _io.BytesIO(buf.getvalue().encode())
        with tempfile.TemporaryDirectory() as tmp:
            path = write_series(self.result, Path(tmp) / "trajectory.csv")
            return _io.BytesIO(path.read_bytes())

    def _traj_json(self) -> _io.BytesIO:
        from tetherdyn.files.jsonable import json_ready as _json_ready

        if self.result is None:
            raise ValueError("click a cell first")
        r = self.result
        obj = {"summary": r.summary(), "series": {k: getattr(r, k) for k in (
            "tau", "theta", "omega", "length", "tension", "phase")}}
        return _io.BytesIO(json.dumps(_json_ready(obj), allow_nan=False).encode())

