from setuptools import find_packages, setup

package_name = 'artveh_mpc'

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/artveh_mpc']),
        ('share/artveh_mpc', ['package.xml']),
    ],
    install_requires=['setuptools'],
    zip_safe=True,
    maintainer='artveh developers',
    maintainer_email='dev@artveh.invalid',
    description='Switching model predictive controller: a bank of linear MPCs on the error-dynamics model '
                'solved with OSQP, selected by measured speed and slip; also the open-loop command source.',
    license='Apache-2.0',
    entry_points={
        'console_scripts': [
            'mpc = artveh_mpc.mpc_node:main',
        ],
    },
)
