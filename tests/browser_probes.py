"""What the browser tests and the dashboard benchmark share: Chromium's flags and the page probes."""

import urllib.request

CHROMIUM_FLAGS = [
    "--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
    "--disable-background-networking", "--disable-component-update", "--disable-sync",
]

# Largest value of the `time` column over every data source of the page's Bokeh documents.
JS_TIME_MAXIMA = """() => {
  const out = [];
  for (const doc of window.Bokeh.documents) {
    for (const m of doc.all_models) {
      const d = m.data;
      if (d && d.time && d.time.length) {
        let mx = -Infinity;
        for (const v of d.time) if (v > mx) mx = v;
        out.push(mx);
      }
    }
  }
  return out;
}"""



def answers_liveness(port: int) -> bool:
    """Whether the Panel server on 127.0.0.1:port answers its /liveness endpoint."""
    try:
        with urllib.request.urlopen(f"http://127.0.0.1:{port}/liveness", timeout=1) as response:
            return response.status == 200
    except OSError:
        return False
