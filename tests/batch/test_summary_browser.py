"""Acceptance 5: the HTML summaries of a batch and of a sweep render in headless Chromium (Debian's
``chromium`` with ``chromium-driver``, driven by selenium): the table and every figure render,
the page logs no error; a screenshot is taken."""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest

from tests.conftest import in_ci

pytestmark = pytest.mark.slow

def _driver():  # noqa: ANN202
    chromium = shutil.which("chromium") or shutil.which("chromium-browser")
    chromedriver = shutil.which("chromedriver")
    try:
        from selenium import webdriver
        from selenium.webdriver.chrome.service import Service
    except ImportError:
        chromium = None
    if chromium is None or chromedriver is None:
        message = "headless Chromium test needs chromium, chromium-driver (Debian) and selenium"
        if in_ci():
            pytest.fail(message)
        pytest.skip(message)
    options = webdriver.ChromeOptions()
    options.binary_location = chromium
    for flag in ("--headless=new", "--no-sandbox", "--disable-gpu", "--disable-dev-shm-usage",
                 "--window-size=1400,1000", "--remote-debugging-address=127.0.0.1", "--no-first-run"):
        options.add_argument(flag)
    options.set_capability("goog:loggingPrefs", {"browser": "ALL"})
    service = Service(executable_path=chromedriver, service_args=["--allowed-ips=127.0.0.1"])
    return webdriver.Chrome(options=options, service=service)


def _check_page(page: Path, screenshot: Path, rows: int, figures: int) -> None:
    from selenium.webdriver.common.by import By

    driver = _driver()
    try:
        driver.get(page.resolve().as_uri())
        assert driver.title.startswith("contourfeed")
        table = driver.find_element(By.TAG_NAME, "table")
        assert table.is_displayed() and table.size["height"] > 50
        assert len(table.find_elements(By.CSS_SELECTOR, "tbody tr")) == rows
        images = driver.find_elements(By.TAG_NAME, "img")
        assert len(images) == figures
        for image in images:
            driver.execute_script("arguments[0].scrollIntoView();", image)
            loaded = driver.execute_script("return arguments[0].complete && arguments[0].naturalWidth", image)
            assert loaded and loaded > 100, image.get_attribute("alt")
            assert image.size["width"] > 100 and image.size["height"] > 100
        assert driver.save_screenshot(str(screenshot))
        errors = [e for e in driver.get_log("browser") if e["level"] in ("SEVERE", "ERROR")]
        assert not errors, errors
    finally:
        driver.quit()
    assert screenshot.stat().st_size > 10_000


def test_batch_summary_in_chromium(faults, tmp_path: Path) -> None:
    out, _ = faults
    _check_page(out / "summary.html", tmp_path / "batch.png", rows=4, figures=1)


def test_sweep_summary_in_chromium(sweep, tmp_path: Path) -> None:
    out, _ = sweep
    _check_page(out / "summary.html", tmp_path / "sweep.png", rows=45, figures=3)
