# The shared volume of docs/cluster/study-indexed-job.yaml: a file of its own, applied once, so
# that deleting the Job (`kubectl delete -f study-indexed-job.yaml`) keeps the results. The 8
# pods may run on different nodes: it must be ReadWriteMany. About 8 GB for the study (20-26 MB
# per 8 s point; `rubsim study --keep summary` keeps 28 kB). Needs Kubernetes 1.29 or later, as
# the Job does.
apiVersion: v1
kind: PersistentVolumeClaim
metadata:
  name: rubsim-results
spec:
  # Said, not left to the cluster's default class, which is often ReadWriteOnce only: name a
  # class of yours that provides ReadWriteMany (NFS, CephFS, EFS, Filestore, Azure Files …).
  storageClassName: rwx
  accessModes: ["ReadWriteMany"]
  resources:
    requests:
      storage: 20Gi
