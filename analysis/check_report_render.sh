#!/usr/bin/env bash
# Proves a report.html renders in a real browser: Debian's chromium, headless, takes a
# screenshot and dumps the DOM; the screenshot must not be blank and every figure must decode.
#   analysis/check_report_render.sh runs/table1/report.html [shot.png]
set -euo pipefail
html=$(realpath "$1"); shot=${2:-${html%.html}.png}
browser=""
for b in chromium chromium-browser google-chrome; do command -v "$b" >/dev/null && { browser=$b; break; }; done
[ -n "$browser" ] || { echo "no chromium: install Debian's chromium (apt-get install chromium)"; exit 77; }
flags=(--headless --no-sandbox --disable-gpu --hide-scrollbars --allow-file-access-from-files)
timeout 120 "$browser" "${flags[@]}" --window-size=1280,3000 --screenshot="$shot" "file://$html" >/dev/null 2>&1
dom=$(mktemp)
# images count as rendered when the browser decoded them (naturalWidth > 0)
cat > "$dom.js.html" <<HTML
<!DOCTYPE html><html><body><iframe id="f" src="file://$html" style="width:1280px;height:3000px"></iframe>
<script>document.getElementById('f').onload=function(){var d=this.contentDocument,im=d.images,ok=0;
for(var i=0;i<im.length;i++){if(im[i].naturalWidth>0)ok++;}
document.body.setAttribute('data-result','images='+im.length+' decoded='+ok+' tables='+d.getElementsByTagName('table').length);};</script></body></html>
HTML
timeout 120 "$browser" "${flags[@]}" --virtual-time-budget=10000 --dump-dom "file://$dom.js.html" > "$dom" 2>/dev/null
result=$(grep -o 'data-result="[^"]*"' "$dom" | head -1 | sed 's/data-result=//; s/"//g')
rm -f "$dom" "$dom.js.html"
[ -s "$shot" ] || { echo "FAIL: no screenshot"; exit 1; }
if py=$("$(dirname "$0")/../scripts/python-with-matplotlib"); then
  "$py" - "$shot" <<'PY'
import sys
import matplotlib.image as mpimg
a = mpimg.imread(sys.argv[1])
std = float(a[..., :3].std())
if std < 0.02:
    sys.exit(f"FAIL: the screenshot is blank (pixel std {std:.4f})")
print(f"screenshot {a.shape[1]}x{a.shape[0]} px, pixel std {std:.3f}")
PY
fi
echo "rendered: $result"
imgs=$(echo "$result" | sed -n 's/.*images=\([0-9]*\).*/\1/p'); dec=$(echo "$result" | sed -n 's/.*decoded=\([0-9]*\).*/\1/p')
[ -n "$imgs" ] && [ "$imgs" -gt 0 ] && [ "$imgs" = "$dec" ] || { echo "FAIL: figures did not decode ($result)"; exit 1; }
echo "ok: $shot"
