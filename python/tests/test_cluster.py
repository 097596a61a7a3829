"""The Kubernetes manifests of docs/cluster/ (issue 32, item 3), checked against the API
schemas of the versions they claim (kubernetes-validate, strict): the Job from 1.29 on, and
1.28's schema refuses it, so the stated minimum is the real one; the results' claim is a file
of its own, so that deleting the Job keeps them; pull policy and storage class are said."""

import kubernetes_validate
import pytest
import yaml

from conftest import REPO

CLUSTER = REPO / "docs" / "cluster"
JOB = CLUSTER / "study-indexed-job.yaml"
CLAIM = CLUSTER / "study-results-claim.yaml"
#: The versions the files claim, and the last one before them.
CLAIMED = ["1.29", "1.30", "1.31", "1.32", "1.33", "1.34", "1.35", "1.36", "1.37"]
BEFORE = "1.28"


def documents(path):
    return [d for d in yaml.safe_load_all(path.read_text()) if d]


@pytest.mark.parametrize("version", CLAIMED)
def test_the_manifests_validate_against_every_version_they_claim(version):
    for path in (JOB, CLAIM):
        for document in documents(path):
            kubernetes_validate.validate(document, version, strict=True)


def test_the_version_before_the_claimed_ones_refuses_the_job():
    (job,) = documents(JOB)
    with pytest.raises(kubernetes_validate.ValidationError):
        kubernetes_validate.validate(job, BEFORE, strict=True)
    assert "Needs Kubernetes 1.29 or later" in JOB.read_text()


def test_deleting_the_job_keeps_the_results_and_nothing_is_left_to_defaults():
    (job,) = documents(JOB)
    (claim,) = documents(CLAIM)
    assert job["kind"] == "Job" and claim["kind"] == "PersistentVolumeClaim"
    pod = job["spec"]["template"]["spec"]
    assert pod["volumes"][0]["persistentVolumeClaim"]["claimName"] == claim["metadata"]["name"]
    assert all(c["imagePullPolicy"] == "IfNotPresent" for c in pod["containers"])
    assert claim["spec"]["storageClassName"] and claim["spec"]["accessModes"] == ["ReadWriteMany"]
