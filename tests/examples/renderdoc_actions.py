"""Checks a RenderDoc capture of one vkao frame, replayed headless with
RenderDoc's Python module (Debian: python3-renderdoc, for /usr/bin/python3).

usage: renderdoc_actions.py CAPTURE.rdc PASSES.txt

PASSES.txt lists the frame's passes in plan order (the capture example
writes it). Checks, failing with exit status 1 and a reason:
  * every pass is a debug-label region of the action tree, in plan order,
    and each region holds the pass's work (a dispatch, draw, copy or clear);
  * every object vkao created carries a name, not RenderDoc's
    "<Type> <id>" default.
Prints the action tree on success.
"""

import re
import sys

import renderdoc as rd

# Object kinds vkao creates itself; the device and its queues are named by
# vkao when it owns the device, which the capture example does, so they are
# checked too. The instance and physical device keep RenderDoc's names:
# RenderDoc 1.24 crashes when asked to name them.
DEFAULT_NAME = re.compile(
    r"^(Device|Queue|Memory|Image|Buffer|Image View|"
    r"Buffer View|Sampler|Shader Module|Pipeline|Pipeline Layout|"
    r"Pipeline Cache|Descriptor Set|Descriptor Set Layout|Descriptor Pool|"
    r"Command Pool|Command Buffer|Query Pool|Semaphore|Fence|Event) \d+$"
)
WORK = (
    rd.ActionFlags.Dispatch
    | rd.ActionFlags.Drawcall
    | rd.ActionFlags.Copy
    | rd.ActionFlags.Clear
    | rd.ActionFlags.Resolve
)


def fail(msg):
    print("renderdoc_actions: " + msg, file=sys.stderr)
    sys.exit(1)


def main():
    if len(sys.argv) != 3:
        fail("usage: renderdoc_actions.py CAPTURE.rdc PASSES.txt")
    capture, passes_file = sys.argv[1], sys.argv[2]
    with open(passes_file) as f:
        passes = [line.strip() for line in f if line.strip()]
    if not passes:
        fail(passes_file + " lists no passes")

    rd.InitialiseReplay(rd.GlobalEnvironment(), [])
    cap = rd.OpenCaptureFile()
    result = cap.OpenFile(capture, "", None)
    if result != rd.ResultCode.Succeeded:
        fail("cannot open %s: %s" % (capture, result))
    if not cap.LocalReplaySupport():
        fail("this RenderDoc cannot replay %s here" % capture)
    result, controller = cap.OpenCapture(rd.ReplayOptions(), None)
    if result != rd.ResultCode.Succeeded:
        fail("cannot replay %s: %s" % (capture, result))
    structured = controller.GetStructuredFile()

    regions = []  # (label, does work) in depth-first order
    lines = []

    def walk(action, depth):
        name = action.GetName(structured)
        lines.append("  " * depth + name)
        if action.flags & rd.ActionFlags.PushMarker:
            works = any(c.flags & WORK for c in action.children)
            regions.append((name, works))
        for child in action.children:
            walk(child, depth + 1)

    for action in controller.GetRootActions():
        walk(action, 0)

    # The passes, in plan order, as a subsequence of the label regions.
    at = 0
    for p in passes:
        while at < len(regions) and regions[at][0] != p:
            at += 1
        if at == len(regions):
            fail(
                "pass %r is not a label region after the ones before it; "
                "regions in the capture: %s" % (p, [r[0] for r in regions])
            )
        if not regions[at][1]:
            fail("label region %r holds no dispatch, draw or copy" % p)
        at += 1

    unnamed = [
        r.name for r in controller.GetResources() if DEFAULT_NAME.match(r.name)
    ]
    controller.Shutdown()
    cap.Shutdown()
    rd.ShutdownReplay()
    if unnamed:
        fail("objects without a vkao name: %s" % ", ".join(sorted(unnamed)))
    print("\n".join(lines))
    print("all %d passes appear as label regions in plan order" % len(passes))


main()
