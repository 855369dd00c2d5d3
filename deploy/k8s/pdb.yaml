# deploy/k8s/pdb.yaml - voluntary disruptions (node drains) keep at least two
# replicas serving.
apiVersion: policy/v1
kind: PodDisruptionBudget
metadata:
  name: understory
  labels:
    app.kubernetes.io/name: understory
spec:
  minAvailable: 2
  selector:
    matchLabels:
      app.kubernetes.io/name: understory
      app.kubernetes.io/component: server
