"""Debian's Chromium for the browser tests, started as this machine allows (no sandbox as root,
no GPU, no background networking: the network is closed and Chromium would keep retrying)."""

CHROMIUM = "/usr/bin/chromium"
ARGS = [
    "--headless=new",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--no-first-run",
]
