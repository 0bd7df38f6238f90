"""Files: atomic writes (``atomic``), temporaries of dead processes (``temps``), write failures (``failures``),
content digests (``digests``), verified reads (``reading``) and worker processes (``processes``).

Every name is importable from ``socialnav.io``.
"""

from __future__ import annotations

from socialnav.io.atomic import Staged as Staged
from socialnav.io.atomic import atomic_dir as atomic_dir
from socialnav.io.atomic import atomic_path as atomic_path
from socialnav.io.atomic import write_atomic as write_atomic
from socialnav.io.atomic import write_json as write_json
from socialnav.io.atomic import write_npz as write_npz
from socialnav.io.digests import DIGEST_SUFFIX as DIGEST_SUFFIX
from socialnav.io.digests import JSON_DIGEST_KEY as JSON_DIGEST_KEY
from socialnav.io.digests import ROW_DIGEST_CHARS as ROW_DIGEST_CHARS
from socialnav.io.digests import check_json_digest as check_json_digest
from socialnav.io.digests import digest_path as digest_path
from socialnav.io.digests import json_digest as json_digest
from socialnav.io.digests import row_digest as row_digest
from socialnav.io.digests import sha256_file as sha256_file
from socialnav.io.digests import verify_digest as verify_digest
from socialnav.io.digests import with_json_digest as with_json_digest
from socialnav.io.digests import write_digest as write_digest
from socialnav.io.failures import artifact_of_temp as artifact_of_temp
from socialnav.io.failures import describe_write_failure as describe_write_failure
from socialnav.io.failures import ensure_writable_dir as ensure_writable_dir
from socialnav.io.failures import os_reason as os_reason
from socialnav.io.processes import PR_SET_PDEATHSIG as PR_SET_PDEATHSIG
from socialnav.io.processes import end_with_parent as end_with_parent
from socialnav.io.processes import ignore_sigint as ignore_sigint
from socialnav.io.processes import sigint_blocked as sigint_blocked
from socialnav.io.reading import decode_text as decode_text
from socialnav.io.reading import read_bytes as read_bytes
from socialnav.io.reading import read_npz as read_npz
from socialnav.io.reading import read_text as read_text
from socialnav.io.reading import read_verified_zip as read_verified_zip
from socialnav.io.temps import LEGACY_TEMP_AGE_S as LEGACY_TEMP_AGE_S
from socialnav.io.temps import new_temp as new_temp
from socialnav.io.temps import remove_stale_temps as remove_stale_temps
from socialnav.io.temps import temp_prefix as temp_prefix
