"""Prints where `cmake --install` puts the package, relative to the install prefix argv[1]:
the site-packages folder this Python reads under that prefix."""
import os
import sys
import sysconfig

prefix = os.path.normpath(sys.argv[1])
if "deb_system" in sysconfig.get_scheme_names():
    # Debian: /usr/lib/python3/dist-packages for its packages, <prefix>/lib/python3.X/dist-packages
    # (on sys.path for /usr/local) for the rest.
    if prefix == "/usr":
        print("lib/python3/dist-packages")
    else:
        print("lib/python%d.%d/dist-packages" % sys.version_info[:2])
else:
    site = sysconfig.get_path("platlib", "posix_prefix", vars={"platbase": prefix, "base": prefix})
    print(os.path.relpath(site, prefix))
