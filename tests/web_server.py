"""Helpers of the web app's tests: one worker pool for the whole session, the app on a live
waitress server in a thread, the CLI's JSON for the same options, headless Chromium.

Chromium (Debian's ``chromium`` and ``chromium-driver``) is installed by ``.ci/run``; where
``CI`` is set a missing browser fails the browser tests instead of skipping them.
"""
from __future__ import annotations

import atexit
import contextlib
import json
import multiprocessing
import os
import shutil
import tempfile
import threading
import time

import pytest

CHROMIUM = "/usr/bin/chromium"
CHROMEDRIVER = "/usr/bin/chromedriver"
CHROMIUM_FLAGS = ("--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
                  "--disable-background-networking", "--disable-component-update", "--disable-sync",
                  "--disable-dev-shm-usage", "--window-size=1280,1000")

_POOL = None


def shared_pool():
    """The session's SolvePool (two workers), started on first use, closed at exit."""
    global _POOL
    if _POOL is None:
        from ankle_design.web.workers import SolvePool

        _POOL = SolvePool(2).start()
        atexit.register(_POOL.close)
    return _POOL


def _forget_the_parents_pool() -> None:
    """In a forked process (mutmut tests each mutant in one) the parent's workers and their
    pipes are not this process's: the first use starts a pool of its own, and the parent's
    workers are no longer counted among this process's children (``active_children``), so
    no test here stops or talks to a worker of the process that forked it."""
    global _POOL
    _POOL = None
    multiprocessing.process._children.clear()


os.register_at_fork(after_in_child=_forget_the_parents_pool)


def make_app(**settings):
    from ankle_design.web.app import WebSettings, create_app

    return create_app(WebSettings(**settings), shared_pool())


@contextlib.contextmanager
def live_server(app, threads: int = 8):
    """``app`` on waitress at a free loopback port for the block; yields its base URL."""
    from waitress import create_server

    server = create_server(app, host="127.0.0.1", port=0, threads=threads)
    thread = threading.Thread(target=server.run, daemon=True)
    thread.start()
    try:
        yield f"http://127.0.0.1:{server.effective_port}/"
    finally:
        def close_all():  # in the server's own loop thread, so its select never sees a closed socket
            for dispatcher in list(server._map.values()):
                dispatcher.close()

        server.trigger.pull_trigger(close_all)
        thread.join(timeout=10)  # the loop ends once its map is empty
        server.task_dispatcher.shutdown()
        assert not thread.is_alive(), "the test server did not stop"


def cli_json(capsys, argv) -> dict | list:
    """What ``ankle-design ARGV`` prints as JSON (exit code 0 asserted)."""
    from studies import cli

    capsys.readouterr()
    code = cli.main(argv)
    out, err = capsys.readouterr()
    assert code == 0, err
    return json.loads(out)


def cli_error(capsys, argv) -> str:
    """The one line ``ankle-design ARGV`` prints on stderr for bad input (exit 2)."""
    from studies import cli

    capsys.readouterr()
    code = cli.main(argv)
    out, err = capsys.readouterr()
    assert code == 2 and out == "", (code, out, err)
    return err.strip()


def patient_argv(body: dict) -> list:
    """``ankle-design patients`` options of a JSON body of POST /api/patient."""
    argv = ["patients", "--json"]
    for key, value in body.items():
        option = "--" + key.replace("_", "-")
        if value is True:
            argv.append(option)
        elif isinstance(value, list):
            argv += [option, *map(repr, value)]
        else:
            argv += [option, value if isinstance(value, str) else repr(value)]
    return argv


def require_chromium():
    """Skip without Chromium and its driver, except where CI is set: fail there."""
    missing = [p for p in (CHROMIUM, CHROMEDRIVER) if not shutil.which(p)]
    try:
        import selenium  # noqa: F401
    except ImportError:
        missing.append("the selenium package")
    if missing:
        message = f"the browser tests need {', '.join(missing)} (.ci/run installs chromium and chromium-driver)"
        if os.environ.get("CI", "").lower() not in ("", "0", "false"):
            pytest.fail(message)
        pytest.skip(message)


def chromium(download_dir):
    """A headless Chromium on a fresh profile that downloads into ``download_dir``; the
    driver is the system's, so selenium-manager downloads nothing."""
    from selenium import webdriver
    from selenium.webdriver.chrome.service import Service

    options = webdriver.ChromeOptions()
    options.binary_location = CHROMIUM
    for flag in CHROMIUM_FLAGS:
        options.add_argument(flag)
    profile = tempfile.mkdtemp(prefix="ankle-chromium-")
    options.add_argument(f"--user-data-dir={profile}")
    options.set_capability("goog:loggingPrefs", {"browser": "ALL"})
    driver = webdriver.Chrome(service=Service(CHROMEDRIVER), options=options)
    driver.execute_cdp_cmd("Browser.setDownloadBehavior", {"behavior": "allow", "downloadPath": str(download_dir)})
    driver._ankle_profile = profile
    return driver


def quit_chromium(driver) -> None:
    driver.quit()
    shutil.rmtree(driver._ankle_profile, ignore_errors=True)


@contextlib.contextmanager
def browser_session(tmp_path_factory, init_script: str | None = None):
    """A headless Chromium for a test module (``driver.downloads``: where it downloads);
    ``init_script`` runs in every page before the page's own scripts."""
    require_chromium()
    downloads = tmp_path_factory.mktemp("downloads")
    driver = chromium(downloads)
    driver.downloads = downloads
    if init_script:
        driver.execute_cdp_cmd("Page.addScriptToEvaluateOnNewDocument", {"source": init_script})
    try:
        yield driver
    finally:
        quit_chromium(driver)


def by_id(driver, id_):
    from selenium.webdriver.common.by import By

    return driver.find_element(By.ID, id_)


def wait_for(condition, timeout=30.0):
    """The first true value of ``condition()``, polled for at most ``timeout`` s."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        value = condition()
        if value:
            return value
        time.sleep(0.05)
    raise AssertionError("timed out waiting for the page")


def post_json(base_url, path, body, raw=False, timeout=120):
    """What ``POST base_url + path`` with the JSON ``body`` answers (parsed, or the bytes)."""
    import urllib.request

    req = urllib.request.Request(base_url + path, data=json.dumps(body).encode(),
                                 headers={"Content-Type": "application/json"})
    with urllib.request.urlopen(req, timeout=timeout) as r:
        data = r.read()
    return data if raw else json.loads(data)


@pytest.fixture(scope="module")
def base_url():
    """The app (no token) on a live waitress server for a test module; its base URL. A test
    module imports this fixture by name. The time limit is generous: the first build pack
    of a worker takes seconds on an idle machine, many times that on a loaded one."""
    with live_server(make_app(time_limit_s=300.0)) as url:
        yield url
