"""``python -m fsjf.viz``: the loopback meshcat server that :class:`fsjf.viz.LiveViewer` starts
as its child process (see :func:`fsjf.viz.live.serve_loopback`)."""

from fsjf.viz.live import serve_loopback

if __name__ == "__main__":
    serve_loopback()
