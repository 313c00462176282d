"""Runs a command where no namespace can be made, as in Docker without
CAP_SYS_ADMIN (Gradescope's containers): a seccomp filter refuses unshare(),
setns() and clone() with any namespace flag, and makes clone3() unknown (its
flags are out of a filter's reach; the C library then falls back to
clone()). With ``capsh --drop=cap_sys_admin`` around it, no mount either.

Debian's Python with python3-seccomp: ``/usr/bin/python3 no_namespaces.py
COMMAND...``.
"""
import errno
import os
import sys

import seccomp

NAMESPACE_FLAGS = (0x00020000, 0x02000000, 0x04000000, 0x08000000, 0x10000000,
                   0x20000000, 0x40000000, 0x00000080)   # NEWNS CGROUP UTS IPC USER PID NET TIME

rules = seccomp.SyscallFilter(defaction=seccomp.ALLOW)
rules.add_rule(seccomp.ERRNO(errno.EPERM), "unshare")
rules.add_rule(seccomp.ERRNO(errno.EPERM), "setns")
rules.add_rule(seccomp.ERRNO(errno.ENOSYS), "clone3")
for flag in NAMESPACE_FLAGS:
    rules.add_rule(seccomp.ERRNO(errno.EPERM), "clone",
                   seccomp.Arg(0, seccomp.MASKED_EQ, flag, flag))
rules.load()
os.execvp(sys.argv[1], sys.argv[1:])
