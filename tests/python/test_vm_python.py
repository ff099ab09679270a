"""The VM image's Python: the site-packages the guest's commands need are in it.

vm_python finds them by importing the guest's modules on the host. numpy is imported at its
first use (satmd_tools._lazy), so importing the tools does not load it; the guest's
`analyze --follow` still needs it (a clean-clone make test-vcan failed on exactly that:
"No module named 'numpy'" in the guest)."""

import os
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
sys.path.insert(0, os.path.join(ROOT, "tests", "can"))

import vm_python  # noqa: E402


def test_guest_trees_carry_what_the_guest_imports_at_first_use():
    _, trees, _ = vm_python.guest_trees(ROOT)
    site = {os.path.basename(t) for t in trees}
    for top in ("numpy", "lcm", "cantools", "can"):
        assert top in site, f"{top} not in the VM image's site-packages: {sorted(site)}"
    # numpy's bundled shared libraries come with it
    assert "numpy.libs" in site
