#!/usr/bin/python3
"""The live page in a real browser (issue 18): polar-fake-camera + polard with [http] on an
ephemeral loopback port, Debian's `chromium --headless=new` driven over the DevTools protocol
(tests/browser/devtools.py). It loads `/` (with --token: `/?token=T`, polard requiring the
token, so every request the page makes must carry it) and checks that

1. #live-image loads a picture of the camera's window (its size times a view downscale);
2. two screenshots of the image (Page.captureScreenshot), some frames apart, are not blank
   and differ (the spheres scene moves in the window at the sensor's centre);
3. the status elements agree with `polarctl status --json` read just before and just after
   them: state equal, frames published between the two reads, fps in/out near polarctl's and
   near the camera's rate, drops within polarctl's;
4. a click on the image fills #pixel-readout with S0, AoLP (in -90..90) and DoLP (in 0..1);
5. #view-select switches the view: intensity is grey, AoLP is coloured;
6. #snapshot-button downloads polard-<serial>-<frame_id>.zip holding metadata.json.

Exit 0: passed; 1: failed (each failure named); 77: skipped (no chromium, no python3-websocket,
no numpy), which ctest reports as skipped (SKIP_RETURN_CODE). Run it in a private network
namespace like the other process tests:
    unshare -n sh -c 'ip link set lo up && ctest --test-dir build -R browser'
"""
import argparse
import os
import re
import shutil
import sys
import tempfile
import time
import zipfile

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import live_web  # noqa: E402

SKIP = 77
CAMERA_W, CAMERA_H, CAMERA_FPS = 320, 256, 10
# The window's offset on the 2448x2048 sensor: its centre, where the spheres scene's cylinder
# moves (its top-left corner is a wall that stays the same from frame to frame).
CAMERA_X, CAMERA_Y = 1064, 896
STATUS_IDS = ["status-state", "status-fps-in", "status-fps-out", "status-frames-published", "status-drops"]
DROP_FIELDS = ["incomplete_buffers", "buffer_timeouts", "buffer_underruns", "buffer_errors", "frame_id_gaps",
               "queue_full", "processing_errors", "publish_errors", "rejected_frames", "skipped_frames"]


class Checks:
    def __init__(self):
        self.failures = []

    def ok(self, condition, what):
        print(("ok:   " if condition else "FAIL: ") + what, flush=True)
        if not condition:
            self.failures.append(what)
        return condition


def skip(why):
    print("SKIPPED: " + why, flush=True)
    sys.exit(SKIP)


def image_rect(browser):
    """#live-image's box in CSS px of the viewport, after scrolling it into view."""
    return browser.evaluate("""(() => {
        const e = document.getElementById('live-image');
        if (!e) return null;
        e.scrollIntoView({block: 'center'});
        const r = e.getBoundingClientRect();
        return {x: r.left, y: r.top, width: r.width, height: r.height};
    })()""")


def image_pixels(browser, np, png_pixels, rect):
    """The screenshot of the image's box, at most ~320 px wide, as float RGB."""
    scale = min(1.0, 320.0 / max(rect["width"], 1))
    clip = {"x": rect["x"], "y": rect["y"], "width": rect["width"], "height": rect["height"], "scale": scale}
    pixels = png_pixels(browser.screenshot_png(clip)).astype(np.float64)
    return pixels[:, :, :3] if pixels.shape[2] >= 3 else np.repeat(pixels[:, :, :1], 3, axis=2)


def chroma(np, rgb):
    """Mean max-min over the channels: 0 for grey pictures, tens for coloured ones."""
    return float(np.mean(rgb.max(axis=2) - rgb.min(axis=2)))


def read_status_elements(browser):
    ids = repr(STATUS_IDS)
    return browser.evaluate("""(() => { const out = {};
        for (const id of %s) { const e = document.getElementById(id);
          out[id] = e ? {value: e.getAttribute('data-value'), text: e.textContent.trim()} : null; }
        return out; })()""" % ids)


def element_number(element):
    """data-value, else the first number in the text ("1,234" or "1 234" read as 1234)."""
    for s in (element.get("value"), element.get("text")):
        if s is None:
            continue
        m = re.search(r"-?\d[\d,\u2009 ]*(?:\.\d+)?(?:[eE][-+]?\d+)?", str(s))
        if m:
            try:
                return float(re.sub(r"[,\u2009 ]", "", m.group(0)))
            except ValueError:
                pass
    return None


def drops_total(st):
    d = st.get("drops", {}) or {}
    return sum(live_web.number(d.get(f)) for f in DROP_FIELDS)


def check_status(checks, browser, bins, control):
    """Step 3: the page's status between two polarctl reads (retried: the page reads
    /api/status about once a second, so it may lag one read)."""
    last = None
    for attempt in range(4):
        before, why = live_web.status(bins, control)
        if not before:
            return checks.ok(False, "polarctl status before the page's: " + why)
        time.sleep(2.2)  # at least two of the page's ~1 s refreshes after `before`
        page = read_status_elements(browser)
        after, why = live_web.status(bins, control)
        if not after:
            return checks.ok(False, "polarctl status after the page's: " + why)
        missing = [i for i in STATUS_IDS if not page.get(i)]
        if missing:
            return checks.ok(False, "status elements present: missing #" + ", #".join(missing))
        published = element_number(page["status-frames-published"])
        lo, hi = live_web.number(before.get("frames_published")), live_web.number(after.get("frames_published"))
        last = (before, page, after, published, lo, hi)
        if published is not None and lo <= published <= hi:
            break
        print("      (attempt %d: page frames published %s, polarctl %d..%d; reading again)" % (
            attempt + 1, published, lo, hi), flush=True)
    before, page, after, published, lo, hi = last
    print("      page: " + ", ".join("#%s=%r" % (k, (v or {}).get("value") or (v or {}).get("text"))
                                    for k, v in page.items()), flush=True)
    checks.ok(published is not None and lo <= published <= hi,
              "#status-frames-published %s within polarctl's %d (before) .. %d (after)" % (published, lo, hi))
    want = live_web.state_name(after.get("state"))
    st = page["status-state"]
    got = live_web.state_name(st.get("value") or st.get("text"))
    checks.ok(got == want or want in live_web.state_name(st.get("text")),
              "#status-state %r equals polarctl's state %s" % (st.get("value") or st.get("text"), want))
    for element, field in (("status-fps-in", "fps_in"), ("status-fps-out", "fps_out")):
        value = element_number(page[element])
        ref = [live_web.number(before.get(field), 0.0), live_web.number(after.get(field), 0.0)]
        near = value is not None and min(ref) - max(1.5, 0.3 * max(ref)) <= value <= max(ref) + max(1.5, 0.3 * max(ref))
        plausible = value is not None and 0.5 * CAMERA_FPS <= value <= 1.5 * CAMERA_FPS
        checks.ok(near and plausible, "#%s %s near polarctl's %s (%.2f .. %.2f) and the camera's %d fps" % (
            element, value, field, min(ref), max(ref), CAMERA_FPS))
    drops = element_number(page["status-drops"])
    checks.ok(drops is not None and 0 <= drops <= drops_total(after),
              "#status-drops %s is a count within polarctl's drops (%d in all causes)" % (drops, drops_total(after)))


def check_pixel(checks, browser, rect):
    """Step 4: a click on the image's centre fills #pixel-readout."""
    before = browser.evaluate("(document.getElementById('pixel-readout') || {}).textContent || ''")
    browser.click(rect["x"] + rect["width"] / 2, rect["y"] + rect["height"] / 2)
    text = browser.wait_for("""(() => { const e = document.getElementById('pixel-readout');
        const t = e ? e.textContent.trim() : '';
        return t !== %r && /S0/.test(t) && /AoLP/.test(t) && /DoLP/.test(t) && /\\d/.test(t) ? t : ''; })()"""
                            % before, 10)
    if not checks.ok(bool(text), "#pixel-readout after a click shows S0/AoLP/DoLP: %r" % (
            text or browser.evaluate("(document.getElementById('pixel-readout') || {}).textContent || null"))):
        return
    # The numbers: the text's, or data-* attributes where the page gives them (the raw values).
    num = r"(-?\d+(?:\.\d+)?(?:[eE][-+]?\d+)?)"
    found = {}
    for key, name in (("s0", "S0"), ("aolp", "AoLP"), ("dolp", "DoLP")):
        m = re.search(name + r"\D{0,12}?" + num, text)
        found[key] = float(m.group(1)) if m else None
    xy = re.match(r"\D*(\d+)\D+?(\d+)", text)
    found["x"], found["y"] = (int(xy.group(1)), int(xy.group(2))) if xy else (None, None)
    data = browser.evaluate("""(() => { const d = document.getElementById('pixel-readout').dataset;
        return {x: d.x, y: d.y, s0: d.s0, aolp: d.aolpDeg, dolp: d.dolp}; })()""") or {}
    for key, value in data.items():
        try:
            found[key] = float(value) if value not in (None, "") else found[key]
        except ValueError:
            pass
    s0, aolp, dolp = found["s0"], found["aolp"], found["dolp"]
    checks.ok(s0 is not None and s0 >= 0, "S0 %s is a number >= 0 (%r)" % (s0, text))
    checks.ok(aolp is not None and -90.0 <= aolp <= 90.0, "AoLP %s is a number in -90..90" % aolp)
    checks.ok(dolp is not None and 0.0 <= dolp <= 1.0, "DoLP %s is a number in 0..1" % dolp)
    if found["x"] is not None and found["y"] is not None:
        x, y = int(found["x"]), int(found["y"])
        checks.ok(abs(x - CAMERA_W / 2) <= 0.1 * CAMERA_W and abs(y - CAMERA_H / 2) <= 0.1 * CAMERA_H,
                  "the readout's pixel (%d, %d) is the centre of the %dx%d window (clicked there)" % (
                      x, y, CAMERA_W, CAMERA_H))


def switch_view(browser, view):
    """Chooses `view` in #view-select (a <select>, or buttons/inputs carrying the view's name)."""
    return browser.evaluate("""(() => { const s = document.getElementById('view-select'); const v = %r;
        if (!s) return 'no #view-select';
        if (s.tagName === 'SELECT') {
          if (![...s.options].some(o => o.value === v)) return 'no option ' + v + ' in #view-select';
          s.value = v; s.dispatchEvent(new Event('input', {bubbles: true}));
          s.dispatchEvent(new Event('change', {bubbles: true})); return 'ok'; }
        const c = [...s.querySelectorAll('button, input, a, [data-view]')].find(e =>
          e.dataset.view === v || e.value === v || e.textContent.trim().toLowerCase() === v);
        if (!c) return 'nothing for ' + v + ' in #view-select';
        c.click(); return 'ok'; })()""" % view)


def wait_picture(browser, timeout):
    """#live-image complete with a picture: [naturalWidth, naturalHeight, src], else None."""
    return browser.wait_for("""(() => { const i = document.getElementById('live-image');
        return i && i.complete && i.naturalWidth > 0 ? [i.naturalWidth, i.naturalHeight, i.src || ''] : null; })()""",
                            timeout)


def check_views(checks, browser, np, png_pixels, rect):
    """Step 5: intensity is grey, AoLP coloured."""
    seen = {}
    for view in ("intensity", "aolp"):
        said = switch_view(browser, view)
        if not checks.ok(said == "ok", "#view-select chooses %s (%s)" % (view, said)):
            return
        browser.wait_for("(() => { const i = document.getElementById('live-image');"
                         " return i && (!/view=/.test(i.src) || i.src.includes('view=%s')); })()" % view, 5)
        time.sleep(1.5)  # the new stream's first pictures
        wait_picture(browser, 10)
        seen[view] = chroma(np, image_pixels(browser, np, png_pixels, image_rect(browser)))
    checks.ok(seen["intensity"] < 4.0, "the intensity view is grey (mean chroma %.1f < 4)" % seen["intensity"])
    checks.ok(seen["aolp"] > 20.0, "the AoLP view is coloured (mean chroma %.1f > 20)" % seen["aolp"])
    switch_view(browser, "composite")


def check_snapshot(checks, browser, serial, workdir):
    """Step 6: the snapshot button downloads the zip."""
    downloads = tempfile.mkdtemp(prefix="downloads-", dir=workdir)
    try:
        browser.call("Browser.setDownloadBehavior", {"behavior": "allow", "downloadPath": downloads})
    except Exception:
        browser.call("Page.setDownloadBehavior", {"behavior": "allow", "downloadPath": downloads})
    said = browser.evaluate("(() => { const b = document.getElementById('snapshot-button');"
                            " if (!b) return 'no #snapshot-button'; b.click(); return 'ok'; })()")
    if not checks.ok(said == "ok", "#snapshot-button clicked (%s)" % said):
        return
    deadline, done = time.monotonic() + 30, []
    while time.monotonic() < deadline and not done:
        done = [f for f in os.listdir(downloads) if f.endswith(".zip")]
        time.sleep(0.3)
    if not checks.ok(bool(done), "a .zip was downloaded within 30 s (in the folder: %s)" % os.listdir(downloads)):
        return
    name = done[0]
    checks.ok(re.fullmatch(r"polard-%s-\d+\.zip" % re.escape(serial), name) is not None,
              "the download is named polard-<serial>-<frame_id>.zip: %s" % name)
    time.sleep(0.5)
    try:
        with zipfile.ZipFile(os.path.join(downloads, name)) as z:
            names = z.namelist()
            bad = z.testzip()
        checks.ok(bad is None and any(n.endswith("metadata.json") for n in names),
                  "the zip reads back and holds metadata.json: %s" % names)
    except zipfile.BadZipFile as e:
        checks.ok(False, "the download is a zip: %s" % e)


def run(args, np, png_pixels, devtools):
    bins = live_web.Binaries(args.build_dir)
    missing = bins.missing()
    if missing:
        print("not built: %s (cmake --build %s --target polard polarctl polar-fake-camera)" % (
            ", ".join(missing), args.build_dir))
        return 1
    checks = Checks()
    workdir = tempfile.mkdtemp(prefix="polar-browser-test-")
    serial = "BR%s%d" % ("T" if args.token else "", os.getpid() % 100000)
    camera = daemon = browser = None
    try:
        camera, why = live_web.start_fake_camera(bins, serial, ["--fps", str(CAMERA_FPS), "--width", str(CAMERA_W),
                                                                "--height", str(CAMERA_H), "--pixel-format",
                                                                "Mono12p", "--scene", "spheres", "--offset-x",
                                                                str(CAMERA_X), "--offset-y", str(CAMERA_Y)])
        if not camera:
            print(why)
            return 1
        http = {"endpoint": "127.0.0.1:0", "view_fps": 10, "stall_timeout_s": 10}
        token = None
        if args.token:
            token = "polard-browser-test-token-%08d-abcdefghij" % os.getpid()
            token_file = os.path.join(workdir, "http.token")
            fd = os.open(token_file, os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o600)
            os.write(fd, (token + "\n").encode())
            os.close(fd)
            http["token_file"] = token_file
        config = live_web.write_config(os.path.join(workdir, serial + ".conf"), serial, {
            "camera": {"lost_after_s": 10, "reconnect_max_backoff_s": 1},
            "demosaic": {"method": "bilinear", "threads": 1},
            "publish": {"endpoint": "tcp://127.0.0.1:*", "planes": "intensity,aolp,dolp"},
            "control": {"endpoint": "tcp://127.0.0.1:*"},
            "http": http})
        daemon, ep, why = live_web.start_polard(bins, config)
        if not daemon:
            print(why)
            return 1
        if not checks.ok(ep.http is not None and ep.http.startswith("http://127.0.0.1:"),
                         "polard serves HTTP on loopback: %s" % ep.http):
            print(daemon.output())
            return 1
        st, why = live_web.wait_streaming(bins, ep.control, 60)
        if not checks.ok(st is not None, "the camera streams (%s)" % (why or "STREAMING")):
            print(daemon.output())
            return 1

        browser = devtools.Chromium(devtools.chromium_binary(), workdir)
        url = ep.http + "/" + ("?token=" + token if token else "")
        browser.call("Page.enable")
        browser.call("Runtime.enable")
        browser.call("Network.enable")
        browser.call("Page.navigate", {"url": url})
        print("      page %s" % url.replace(token, "<token>") if token else "      page %s" % url, flush=True)

        # 1. The picture.
        picture = wait_picture(browser, 30)
        if not checks.ok(bool(picture), "#live-image loaded a picture within 30 s"):
            print(browser.evaluate("document.documentElement.outerHTML.slice(0, 2000)"))
            return 1
        w, h = picture[0], picture[1]
        factor = CAMERA_W / w if w else 0
        checks.ok(factor in (1, 2, 4, 8) and abs(h * factor - CAMERA_H) <= factor,
                  "the picture is %dx%d: the %dx%d window downscaled by %g" % (w, h, CAMERA_W, CAMERA_H, factor))

        # 2. Two screenshots some frames apart.
        rect = image_rect(browser)
        checks.ok(rect is not None and rect["width"] >= 50 and rect["height"] >= 40,
                  "#live-image is shown (%s)" % rect)
        first = image_pixels(browser, np, png_pixels, rect)
        published0 = live_web.number((live_web.status(bins, ep.control)[0] or {}).get("frames_published"))
        start = time.monotonic()
        while time.monotonic() - start < 10:
            time.sleep(0.5)
            now = live_web.number((live_web.status(bins, ep.control)[0] or {}).get("frames_published"))
            if now - published0 >= 15 and time.monotonic() - start >= 2:
                break
        second = image_pixels(browser, np, png_pixels, image_rect(browser))
        for name, shot in (("first", first), ("second", second)):
            grey = shot.mean(axis=2)
            checks.ok(float(grey.std()) > 5.0 and float(grey.max() - grey.min()) > 40,
                      "the %s screenshot (%dx%d) is not blank: grey std %.1f, range %.0f..%.0f" % (
                          name, shot.shape[1], shot.shape[0], grey.std(), grey.min(), grey.max()))
        if first.shape == second.shape:
            diff = abs(first - second).max(axis=2)
            changed = float((diff > 12).mean())
            checks.ok(changed >= 0.002, "the image changed between the screenshots (%d frames published apart): "
                                        "%.2f%% of pixels by > 12, mean |diff| %.2f" % (
                                            now - published0, 100 * changed, diff.mean()))
        else:
            checks.ok(False, "the two screenshots have one size: %s vs %s" % (first.shape, second.shape))

        # 3. The status text against polarctl.
        check_status(checks, browser, bins, ep.control)
        # 4. A pixel.
        check_pixel(checks, browser, image_rect(browser))
        # 5. The views.
        check_views(checks, browser, np, png_pixels, rect)
        # 6. The snapshot.
        check_snapshot(checks, browser, serial, workdir)

        st, _ = live_web.status(bins, ep.control)
        httpst = (st or {}).get("http", {})
        print("      StatusReply.http: %s" % {k: v for k, v in httpst.items() if k != "endpoint"}, flush=True)
        if token:
            # Every request of the page to polard carried the token and none got 401. The browser's
            # own /favicon.ico request carries none (401, counted in requests_denied): not the page's.
            responses = [(e["params"]["response"]["url"], e["params"]["response"]["status"]) for e in browser.events
                         if e.get("method") == "Network.responseReceived"]
            page_requests = [(u, code) for u, code in responses
                             if u.startswith(ep.http) and not u.startswith(ep.http + "/favicon.ico")]
            without = [u.replace(token, "<token>") for u, _ in page_requests if "token=" + token not in u]
            denied = [u.replace(token, "<token>") for u, code in page_requests if code == 401]
            checks.ok(httpst.get("token_required") is True and page_requests and not without and not denied,
                      "the page's %d requests carried ?token= (without: %s) and none got 401 (%s); polard "
                      "requires it (token_required %s, requests_denied %s)" % (
                          len(page_requests), without[:5], denied[:5], httpst.get("token_required"),
                          httpst.get("requests_denied", 0)))
        if checks.failures and browser:
            print("chromium's log (tail):\n" + browser.log_tail())
    except Exception as e:  # a DevTools or process error fails the test with its reason
        import traceback
        traceback.print_exc()
        checks.ok(False, "the test ran to its end (%s: %s)" % (type(e).__name__, e))
        if browser:
            print("chromium's log (tail):\n" + browser.log_tail())
    finally:
        if browser:
            browser.close()
        if checks.failures and daemon:
            print("polard's output (tail):\n" + daemon.output())
        if daemon:
            daemon.close()
        if camera:
            camera.close()
        shutil.rmtree(workdir, ignore_errors=True)
    if checks.failures:
        print("\n%d check(s) failed:\n  %s" % (len(checks.failures), "\n  ".join(checks.failures)))
        return 1
    print("\nall checks passed")
    return 0


def main():
    sys.stdout.reconfigure(line_buffering=True)
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                formatter_class=argparse.RawDescriptionHelpFormatter, epilog=__doc__)
    p.add_argument("--build-dir", default=os.path.join(live_web.SOURCE_DIR, "build"))
    p.add_argument("--token", action="store_true", help="polard requires a token; the page gets it as ?token=")
    args = p.parse_args()
    try:
        import websocket  # noqa: F401
    except ImportError:
        skip("python3-websocket is not installed (scripts/bootstrap.sh installs it)")
    try:
        import numpy as np
    except ImportError:
        skip("python3-numpy is not installed")
    import devtools
    from png_pixels import png_pixels
    if not devtools.chromium_binary():
        skip("chromium is not installed (scripts/bootstrap.sh installs Debian's chromium)")
    sys.exit(run(args, np, png_pixels, devtools))


if __name__ == "__main__":
    main()
