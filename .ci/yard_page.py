"""Drives the yard page in Chromium over the DevTools protocol: waits for the delivery to show,
screenshots it, starts a crawler (the command after the first two arguments), waits, without
reloading, for a plate to show done with a link to its report, and screenshots again."""
import base64, json, subprocess, sys, time, urllib.request

import websocket

port, out, crawler = sys.argv[1], sys.argv[2], sys.argv[3:]


def targets():
    for _ in range(100):
        try:
            with urllib.request.urlopen(f"http://127.0.0.1:{port}/json/list") as r:
                pages = [t for t in json.load(r) if t["type"] == "page"]
                if pages:
                    return pages
        except OSError:
            pass
        time.sleep(0.2)
    sys.exit("no Chromium page to drive")


ws = websocket.create_connection(targets()[0]["webSocketDebuggerUrl"], timeout=30, suppress_origin=True)
seq = 0


def call(method, **params):
    global seq
    seq += 1
    ws.send(json.dumps({"id": seq, "method": method, "params": params}))
    while True:
        m = json.loads(ws.recv())
        if m.get("id") == seq:
            if "error" in m:
                sys.exit(f"{method}: {m['error']}")
            return m["result"]


def js(expr):
    r = call("Runtime.evaluate", expression=expr, returnByValue=True)
    return r["result"].get("value")


def wait(expr, what, limit):
    t0 = time.time()
    while time.time() - t0 < limit:
        v = js(expr)
        if v:
            return v
        time.sleep(0.5)
    shot("failed")
    sys.exit(f"the page never showed {what}; it shows: {js('document.body.innerText')}")


def shot(name):
    png = base64.b64decode(call("Page.captureScreenshot", format="png")["data"])
    with open(f"{out}/yard-page-{name}.png", "wb") as f:
        f.write(png)
    print(f"yard page: {out}/yard-page-{name}.png ({len(png)} bytes)")


wait("document.querySelectorAll('#plates tbody tr').length === 6", "the six plates", 30)
wait("document.getElementById('conn').textContent === 'live'", "the live link", 30)
js("window.__loaded_once = true")
assert js("document.body.innerText.includes('YT-5')"), "plate YT-5 missing"
shot("queued")
proc = subprocess.Popen(crawler)
try:
    wait("document.querySelector('#plates tr[data-state=done] a[href$=\"report.html\"]') !== null",
         "a plate done with its report", 180)
    wait("[...document.querySelectorAll('#crawlers tbody tr')].some(r => r.dataset.crawler === 'alpha')",
         "the crawler", 10)
    # Still the page first loaded: the update came live, not by a reload.
    assert js("window.__loaded_once === true"), "the page reloaded"
    shot("done")
finally:
    proc.terminate()
    proc.wait()
print("yard page: loads, shows the delivery, updates live when a plate finishes")
