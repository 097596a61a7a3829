# studies/controller-gains.toml as a Kubernetes indexed Job of 8 shards (docs/studies.md,
# "Sharding and merge"). Pod I runs shard I of 8 into /results/shard-I on a shared volume.
#
# Needs Kubernetes 1.29 or later, cluster and kubectl: an older API server or client drops
# `completionMode` and `podFailurePolicy` without a word, and then every pod exits 2
# ("JOB_COMPLETION_INDEX is not set") and is retried. python/tests/test_cluster.py checks this
# file against the API schemas of 1.29 to 1.37 (and that 1.28's refuses it).
# rubsim reads I from JOB_COMPLETION_INDEX, which the Job controller sets in every pod of an
# Indexed Job, and N from --shards 8 (= completions). 336 points, 42 per pod.
#
# The image `rubsim:latest` is a placeholder: an image with the rubsim binary on PATH (with
# rubsim-plant and rubsim-controller beside it, for --cosim) and this repository's studies/ and
# scenarios/ in its working directory /rubsim, e.g. `cargo build --release` and a COPY of
# target/release/rubsim* to /usr/local/bin and of studies/ and scenarios/ to /rubsim/.
#
# The command runs through `sh -c` so that the shell expands $JOB_COMPLETION_INDEX: Kubernetes'
# own $(VAR) expansion in command/args covers only variables declared in the container's env.
#
#   kubectl apply -f docs/cluster/study-results-claim.yaml    # once: the results' volume
#   kubectl apply -f docs/cluster/study-indexed-job.yaml
#   kubectl wait --for=condition=complete job/rubsim-controller-gains --timeout=2h
#
# The claim is a file of its own so that `kubectl delete -f` of this one removes the Job and
# keeps the results.
#
# Then merge the shards, in a pod that mounts the same claim: save the commented Job at the end
# of this file without its leading "# " as merge.yaml, and
#
#   kubectl apply -f merge.yaml
#   kubectl logs -f job/rubsim-controller-gains-merge
#
# A pod that fails or is evicted is replaced (backoffLimit); the new pod resumes its shard from
# the volume, keeping the points already finished. Exit code 2 (bad input) fails the Job at once:
# a retry would only repeat it. Exit code 0 means every point of the shard is recorded, a failed
# point with its error (status `failed`) in the table.
---
apiVersion: batch/v1
kind: Job
metadata:
  name: rubsim-controller-gains
spec:
  completionMode: Indexed
  completions: 8
  parallelism: 8
  backoffLimit: 8
  podFailurePolicy:
    rules:
      - action: FailJob
        onExitCodes:
          containerName: study
          operator: In
          values: [2]
  template:
    spec:
      restartPolicy: Never
      containers:
        - name: study
          image: rubsim:latest
          # Said, not implied: with the tag `latest` Kubernetes would pull on every pod start.
          imagePullPolicy: IfNotPresent
          workingDir: /rubsim
          command: ["sh", "-c"]
          args:
            - 'exec rubsim study studies/controller-gains.toml --out /results/shard-$JOB_COMPLETION_INDEX --shards 8 --jobs 2 --quiet'
          resources:
            requests:
              cpu: "2"
              memory: 1Gi
            limits:
              memory: 2Gi
          volumeMounts:
            - name: results
              mountPath: /results
      volumes:
        - name: results
          persistentVolumeClaim:
            claimName: rubsim-results
# The merge, once the Job above is complete (merge.yaml):
#
# apiVersion: batch/v1
# kind: Job
# metadata:
#   name: rubsim-controller-gains-merge
# spec:
#   backoffLimit: 0
#   template:
#     spec:
#       restartPolicy: Never
#       containers:
#         - name: merge
#           image: rubsim:latest
#           imagePullPolicy: IfNotPresent
#           workingDir: /rubsim
#           command: ["sh", "-c"]
#           args:
#             - 'rubsim study merge /results/shard-* --out /results/merged && rubsim study /results/merged --best'
#           volumeMounts:
#             - name: results
#               mountPath: /results
#       volumes:
#         - name: results
#           persistentVolumeClaim:
#             claimName: rubsim-results
