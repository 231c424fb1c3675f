"""The canvas every report figure is drawn on, and the record a drawn figure becomes.

``matplotlib.figure.Figure`` is used directly, without pyplot, so no global state or interactive
backend is involved and two builds give the same bytes. Figures are PNG, reduced to a 128-colour
palette (a 3-4x smaller file at no visible loss for line art and scatter plots) so the committed
sample report stays small. matplotlib and PIL are imported inside the functions (heavy, optional).
"""
from __future__ import annotations

import io
from dataclasses import dataclass

__all__ = ["DPI", "Figure", "new_figure", "render_png", "use_report_style"]

DPI = 100


@dataclass
class Figure:
    """A rendered figure: file name (``figures/<name>.png`` or ``.jpg``), caption, alt text and image bytes."""

    name: str
    title: str
    caption: str
    png: bytes  # the encoded image: PNG, or what ``mime`` says (robot filmstrips are JPEG)
    mime: str = "image/png"

    @property
    def filename(self) -> str:
        return f"{self.name}.{'jpg' if self.mime == 'image/jpeg' else 'png'}"


def new_figure(width: float, height: float):
    """An empty matplotlib figure ``width`` x ``height`` inches on its own Agg canvas (no pyplot)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure as MplFigure

    fig = MplFigure(figsize=(width, height), dpi=DPI, layout="constrained")
    FigureCanvasAgg(fig)
    return fig


def render_png(fig) -> bytes:
    """PNG bytes of a matplotlib figure, palette-reduced; deterministic for the same inputs."""
    from PIL import Image

    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=DPI, metadata={"Software": None})
    image = Image.open(io.BytesIO(buf.getvalue())).convert("RGB")
    small = image.quantize(colors=128, method=Image.Quantize.MEDIANCUT, dither=Image.Dither.NONE)
    out = io.BytesIO()
    small.save(out, format="PNG", optimize=True)
    return out.getvalue()


def use_report_style() -> None:
    """The report's font sizes and spines, for every figure drawn after it."""
    import matplotlib

    matplotlib.rcParams.update(
        {"font.size": 8, "axes.titlesize": 9, "axes.labelsize": 8, "legend.fontsize": 7,
         "xtick.labelsize": 7, "ytick.labelsize": 7, "axes.spines.top": False, "axes.spines.right": False}
    )
