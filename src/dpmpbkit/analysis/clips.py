"""Clips of a filmed push trial: each picture of the robot above two strips, z_x - z_x^offset
and theta_ref over the trial with a cursor at the picture's time, and the controller's
name and E_z on the picture; written as an animated GIF."""

from __future__ import annotations

import io

import numpy as np

from ..robot import TENSION
from .metrics import push_metrics


def _strips(clip, period_s: float, width: int, height: int):
    """The strips as an RGB array, and a function from time to the cursor's pixel column."""
    import matplotlib

    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    rec = clip.record
    t = np.arange(rec.s.shape[1]) * period_s
    dpi = 100
    fig, axes = plt.subplots(2, 1, figsize=(width / dpi, height / dpi), dpi=dpi, sharex=True)
    z = (rec.s[0, :, 0] - rec.z_offset[0, 0]) * 100
    axes[0].plot(t, z, "-o", ms=2, lw=1, color="C1")
    axes[0].set_ylabel(r"$z_x - z_x^{off}$" + "\n[cm]", fontsize=7)
    axes[1].plot(t[:-1], rec.u[0] * 1e3, "-o", ms=2, lw=1, color="C0")
    axes[1].set_ylabel(r"$\theta^{ref}$" + "\n[mrad]", fontsize=7)
    axes[1].set_xlabel("time after the push starts [s]", fontsize=7)
    t0 = min(float(clip.frame_time_s[0]), 0.0)
    for ax in axes:
        ax.axhline(0, color="0.6", lw=0.6)
        ax.axvspan(0, rec.info["duration_s"], color="orange", alpha=0.25, lw=0)
        ax.tick_params(labelsize=6)
        ax.grid(alpha=0.3)
        ax.set_xlim(t0, t[-1])
    fig.subplots_adjust(left=0.17, right=0.98, top=0.97, bottom=0.2, hspace=0.15)
    fig.canvas.draw()
    image = np.asarray(fig.canvas.buffer_rgba())[..., :3].copy()
    to_pixel = axes[0].transData
    top = int(round(height - axes[0].get_position().y1 * height))
    bottom = int(round(height - axes[1].get_position().y0 * height))
    plt.close(fig)
    return image, (lambda time: int(round(to_pixel.transform((time, 0.0))[0]))), (top, bottom)


def _floor_inset(draw, hull: np.ndarray, zmp: np.ndarray, corner: tuple[int, int], size: int) -> None:
    """The feet seen from above: the support polygon (green) and the ZMP (red), 0.5 m wide."""
    x0, y0 = corner
    scale = size / 0.5  # pixels per metre

    def px(p):  # floor x (forward) to the right, floor y up
        return (x0 + size / 2 + p[0] * scale, y0 + size / 2 - p[1] * scale)

    draw.rectangle((x0, y0, x0 + size, y0 + size), fill=(245, 245, 245), outline=(120, 120, 120))
    if len(hull) >= 2:  # no polygon while the feet do not touch the floor
        draw.polygon([px(p) for p in hull], outline=(20, 150, 50), width=2)
    if np.all(np.isfinite(zmp)):
        cx, cy = px(zmp)
        draw.ellipse((cx - 4, cy - 4, cx + 4, cy + 4), fill=(215, 20, 20))
    draw.text((x0 + 4, y0 + 2), "feet, from above", fill=(60, 60, 60))


def compose_clip(clip, label: str, period_s: float, strip_height: int | None = None) -> list:
    """The clip's frames as PIL images: the picture with ``label`` and E_z, the strips below."""
    from PIL import Image, ImageDraw

    h, w = clip.frames[0].shape[:2]
    strip_height = strip_height or int(0.55 * h)
    strips, column, (top, bottom) = _strips(clip, period_s, w, strip_height)
    m = push_metrics(clip.record, TENSION)
    fell = ", fell" if m["falls"] else ""
    text = f"{label}\nE_z = {m['E_z']:.3f} m{fell}"
    images = []
    inset = h // 3
    for k, (frame, time) in enumerate(zip(clip.frames, clip.frame_time_s)):
        canvas = Image.new("RGB", (w, h + strip_height), "white")
        canvas.paste(Image.fromarray(frame), (0, 0))
        canvas.paste(Image.fromarray(strips), (0, h))
        draw = ImageDraw.Draw(canvas)
        caption = text + f"\nt = {time:+.2f} s"
        box = draw.multiline_textbbox((8, 6), caption)
        draw.rectangle((box[0] - 4, box[1] - 3, box[2] + 4, box[3] + 3), fill=(255, 255, 255))
        draw.multiline_text((8, 6), caption, fill=(0, 0, 0))
        _floor_inset(draw, clip.support[k], clip.zmp[k], (w - inset - 6, h - inset - 6), inset)
        x = column(max(time, float(clip.frame_time_s[0])))
        draw.line([(x, h + top), (x, h + bottom)], fill=(200, 0, 0), width=2)
        images.append(canvas)
    return images


VIDEO_FORMATS = (".gif", ".mp4")  # what a clip can be written as, chosen by the file's suffix


def check_video_path(path: str) -> str:
    """The suffix of a clip's path (one of VIDEO_FORMATS), or a ValueError naming the choices."""
    from pathlib import Path

    suffix = Path(path).suffix.lower()
    if suffix not in VIDEO_FORMATS:
        raise ValueError(f"--out {path}: a clip is written as {' or '.join(VIDEO_FORMATS)} (name it so)")
    return suffix


def clip_bytes(images: list, fps: float, colors: int, suffix: str) -> bytes:
    """The clip as an animated GIF or an H.264 MP4, by ``suffix``."""
    return mp4_bytes(images, fps) if check_video_path(f"clip{suffix}") == ".mp4" else gif_bytes(images, fps, colors)


def mp4_bytes(images: list, fps: float) -> bytes:
    """An H.264 MP4 (yuv420p, plays in browsers) of PIL images at ``fps``, through the ffmpeg binary
    that imageio-ffmpeg ships in its wheel; bit-exact flags, so equal frames give equal bytes."""
    import os
    import tempfile

    import imageio_ffmpeg
    import numpy as np

    w, h = images[0].size
    w2, h2 = w + w % 2, h + h % 2  # yuv420p needs even sides: pad with white
    with tempfile.TemporaryDirectory() as folder:
        path = os.path.join(folder, "clip.mp4")
        writer = imageio_ffmpeg.write_frames(path, (w2, h2), fps=fps, codec="libx264", pix_fmt_out="yuv420p",
                                             macro_block_size=1, quality=None,
                                             output_params=["-fflags", "+bitexact", "-flags:v", "+bitexact",
                                                            "-crf", "20", "-threads", "1"])
        writer.send(None)
        for image in images:
            frame = np.full((h2, w2, 3), 255, dtype=np.uint8)
            frame[:h, :w] = np.asarray(image.convert("RGB"))
            writer.send(frame)
        writer.close()
        with open(path, "rb") as fh:
            return fh.read()


def gif_bytes(images: list, fps: float, colors: int) -> bytes:
    """An animated GIF (looping, one adaptive palette per frame) of PIL images at ``fps``."""
    from PIL import Image

    frames = [im.convert("P", palette=Image.Palette.ADAPTIVE, colors=colors) for im in images]
    buffer = io.BytesIO()
    frames[0].save(buffer, format="GIF", save_all=True, append_images=frames[1:], duration=int(round(1000 / fps)),
                   loop=0, optimize=True)
    return buffer.getvalue()
